#pragma once
// The engine's one tensor type: a non-owning view (dtype, shape, pointer, quantization) into the
// weight block or the arena. Kernels take views and never allocate; who owns the bytes is the
// Model (weights) or the Arena (activations), never the view.
//
// Layout rule: activations are NHWC (batch, height, width, channels), the layout XNNPACK's
// kernels take, so no kernel transposes on the way; the PyTorch reference is NCHW, and the
// model-file loader and the parity tests convert at their edges. Convolution weights are
// OHWI (out, kernel h, kernel w, in / groups), converted from PyTorch's OIHW at load.
#include <array>
#include <cstddef>
#include <cstdint>
#include <initializer_list>

namespace dfgap::engine {

enum class DType : uint8_t { kF32, kF16, kI8, kU8, kI32 };

constexpr size_t dtype_size(DType t) {
  switch (t) {
    case DType::kF32: case DType::kI32: return 4;
    case DType::kF16: return 2;
    case DType::kI8: case DType::kU8: return 1;
  }
  return 0;
}

inline constexpr int kMaxRank = 8;

struct Shape {
  std::array<int64_t, kMaxRank> dims{};
  int rank = 0;

  Shape() = default;
  Shape(std::initializer_list<int64_t> d) : rank(static_cast<int>(d.size())) {
    int i = 0;
    for (int64_t v : d) dims[static_cast<size_t>(i++)] = v;
  }
  int64_t operator[](int i) const { return dims[static_cast<size_t>(i)]; }
  int64_t& operator[](int i) { return dims[static_cast<size_t>(i)]; }
  int64_t elements() const {
    int64_t n = 1;
    for (int i = 0; i < rank; ++i) n *= dims[static_cast<size_t>(i)];
    return n;
  }
  bool operator==(const Shape& o) const {
    if (rank != o.rank) return false;
    for (int i = 0; i < rank; ++i)
      if (dims[static_cast<size_t>(i)] != o.dims[static_cast<size_t>(i)]) return false;
    return true;
  }
};

// Affine int8 / uint8 quantization, real = scale * (q - zero_point). Per-tensor when
// channel_scales is null; otherwise symmetric per channel along `axis` (zero point 0), with
// channel_scales pointing at shape[axis] floats that live as long as the model.
struct Quantization {
  float scale = 1.0f;
  int32_t zero_point = 0;
  const float* channel_scales = nullptr;
  int axis = 0;
};

struct Tensor {
  DType dtype = DType::kF32;
  Shape shape;
  void* data = nullptr;
  Quantization quant;

  size_t bytes() const { return static_cast<size_t>(shape.elements()) * dtype_size(dtype); }
  template <class T> T* as() const { return static_cast<T*>(data); }
};

}  // namespace dfgap::engine
