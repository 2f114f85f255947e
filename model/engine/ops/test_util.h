#pragma once
// Test-only helpers for the kernel tests: tensors that own their bytes, seeded random fills, the
// tolerance comparison every optimized-vs-reference test uses, and the torch fixture reader.
#include <cstdint>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "dataset/npz.h"
#include "model/engine/tensor.h"

namespace dfgap::engine::ops::testing {

template <class T>
constexpr DType dtype_of() {
  if constexpr (std::is_same_v<T, float>) return DType::kF32;
  else if constexpr (std::is_same_v<T, int8_t>) return DType::kI8;
  else return DType::kI32;
}

// XNNPACK reads (never writes) up to XNN_EXTRA_BYTES past the end of its inputs; the arena pads
// for it, and so does Owned, by capacity beyond the vector's size.
inline constexpr size_t kReadPadBytes = 16;

// A tensor view plus the vector that holds its bytes (the arena's role in tests). Copying keeps
// the view pointing at the copy's own storage. Assigning `data` a same-size list keeps storage.
template <class T>
struct Owned {
  std::vector<T> data;
  Tensor t;
  explicit Owned(const Shape& s, T fill = T{}) {
    data.reserve(static_cast<size_t>(s.elements()) + kReadPadBytes / sizeof(T));
    data.assign(static_cast<size_t>(s.elements()), fill);
    t.dtype = dtype_of<T>();
    t.shape = s;
    t.data = data.data();
  }
  Owned(const Owned& o) : t(o.t) {
    data.reserve(o.data.size() + kReadPadBytes / sizeof(T));
    data.assign(o.data.begin(), o.data.end());
    t.data = data.data();
  }
  Owned& operator=(const Owned&) = delete;
  T* p() { return data.data(); }
};

template <class T>
void fill_uniform(Owned<T>& o, std::mt19937& rng, double lo, double hi) {
  if constexpr (std::is_floating_point_v<T>) {
    std::uniform_real_distribution<float> d(static_cast<float>(lo), static_cast<float>(hi));
    for (T& v : o.data) v = d(rng);
  } else {
    std::uniform_int_distribution<int> d(static_cast<int>(lo), static_cast<int>(hi));
    for (T& v : o.data) v = static_cast<T>(d(rng));
  }
}

// |got - want| <= abs + rel * |want| elementwise; reports the worst element.
::testing::AssertionResult all_close(const std::vector<float>& got, const std::vector<float>& want,
                                     double rel, double abs);

// |got - want| <= lsb for int8 outputs.
::testing::AssertionResult within_lsb(const std::vector<int8_t>& got, const std::vector<int8_t>& want,
                                      int lsb);

// A random int8 problem of the qc8 kind (ops/quantized.h): activations with a zero point,
// per-output-channel weight scales, int32 bias, and an output scale that puts the results across
// most of the int8 range (some saturate). `taps` is the number of products per output.
struct QuantizedProblem {
  Owned<int8_t> x, w, y;
  Owned<int32_t> bias;
  std::vector<float> weight_scales;
  QuantizedProblem(const Shape& in, const Shape& weights, const Shape& out, int64_t taps, std::mt19937& rng);
  QuantizedProblem(const QuantizedProblem&) = delete;
};

// The torch fixtures (tests/fixtures/engine/ops_torch.npz, from make_torch_fixtures.py).
class TorchFixtures {
 public:
  static const TorchFixtures& get();
  // Asserts (fails the test) when the key is missing; shape as stored.
  Owned<float> tensor(const std::string& key) const;

 private:
  std::map<std::string, NpyArray> arrays_;
  std::string error_;
};

}  // namespace dfgap::engine::ops::testing
