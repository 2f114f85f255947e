#pragma once
// Typed slices carved out of one caller-owned scratch block, so a composite kernel's scratch
// (proposal selection, detection post-processing) is one arena allocation sized at setup.
// A carver over an empty block only counts: used() is then the size to ask the arena for.
#include <cstddef>
#include <cstdint>
#include <span>

namespace dfgap::engine::detect {

class ScratchCarver {
 public:
  ScratchCarver() = default;
  explicit ScratchCarver(std::span<std::byte> block) : block_(block) {}

  // n elements of T aligned for T; an empty span (and ok() false) once the block is exhausted,
  // or always when counting.
  template <class T>
  std::span<T> take(size_t n) {
    const size_t start = (used_ + alignof(T) - 1) / alignof(T) * alignof(T);
    used_ = start + n * sizeof(T);
    if (used_ > block_.size()) {
      ok_ = false;
      return {};
    }
    return {reinterpret_cast<T*>(block_.data() + start), n};
  }
  bool ok() const { return ok_ && used_ <= block_.size(); }
  // Bytes taken so far, alignment padding included; add alignof(std::max_align_t) when the
  // block's own start may be unaligned.
  size_t used() const { return used_; }

 private:
  std::span<std::byte> block_;
  size_t used_ = 0;
  bool ok_ = true;
};

}  // namespace dfgap::engine::detect
