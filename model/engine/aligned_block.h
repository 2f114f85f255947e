#pragma once
// One owned, 64-byte aligned, zero-filled block of bytes: the arena, the converted weights and
// in-memory model files each live in one, allocated once at setup. 64 bytes is a cache line and
// the widest vector load (AVX-512), so a kernel may load whole vectors from any tensor start.
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <memory>

namespace dfgap::engine {

inline constexpr size_t kTensorAlignment = 64;

// Rounds n up to the tensor alignment; the caller has checked that n + 63 does not overflow.
constexpr size_t align_up(size_t n) {
  return (n + kTensorAlignment - 1) / kTensorAlignment * kTensorAlignment;
}

class AlignedBlock {
 public:
  AlignedBlock() = default;
  // Null on allocation failure (check data() or bytes() at setup). Zero bytes gives a valid
  // empty block.
  static AlignedBlock allocate(size_t bytes) {
    AlignedBlock b;
    if (bytes == 0) return b;
    void* p = std::aligned_alloc(kTensorAlignment, align_up(bytes));
    if (p == nullptr) return b;
    std::memset(p, 0, align_up(bytes));
    b.data_.reset(static_cast<std::byte*>(p));
    b.bytes_ = bytes;
    return b;
  }

  std::byte* data() const { return data_.get(); }
  size_t bytes() const { return bytes_; }

 private:
  struct Free {
    void operator()(std::byte* p) const { std::free(p); }
  };
  std::unique_ptr<std::byte, Free> data_;
  size_t bytes_ = 0;
};

}  // namespace dfgap::engine
