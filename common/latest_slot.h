#pragma once
// A single-slot "latest wins" hand-off between one writer and one reader thread: a triple buffer.
// The writer never waits and never allocates; the reader gets the newest value written since its
// last take, and values it never took are counted as replaced.
#include <array>
#include <atomic>
#include <cstdint>

namespace dfgap {

template <class T>
class LatestSlot {
 public:
  LatestSlot() = default;
  // Every buffer a copy of initial: values that own memory are sized once, here, so that a
  // put_with that only overwrites them never allocates.
  explicit LatestSlot(const T& initial) : buffers_{initial, initial, initial} {}

  // Writer: copies value into the back buffer and makes it the newest.
  void put(const T& value) {
    buffers_[back_] = value;
    const uint32_t previous = middle_.exchange(back_ | kFresh, std::memory_order_acq_rel);
    if (previous & kFresh) replaced_.fetch_add(1, std::memory_order_relaxed);
    back_ = previous & kIndexMask;
  }

  // Writer: fill(T&) writes the back buffer in place, then it is the newest. For values too large
  // to build twice; fill finds whatever that buffer held before (an older value, or initial).
  template <class F>
  void put_with(F&& fill) {
    fill(buffers_[back_]);
    const uint32_t previous = middle_.exchange(back_ | kFresh, std::memory_order_acq_rel);
    if (previous & kFresh) replaced_.fetch_add(1, std::memory_order_relaxed);
    back_ = previous & kIndexMask;
  }

  // Reader: the newest value not yet taken, or nullptr. The pointer stays valid until the next take.
  const T* take() {
    if (!(middle_.load(std::memory_order_acquire) & kFresh)) return nullptr;
    const uint32_t previous = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = previous & kIndexMask;
    return &buffers_[front_];
  }

  bool has_new() const { return middle_.load(std::memory_order_acquire) & kFresh; }
  uint32_t replaced() const { return replaced_.load(std::memory_order_relaxed); }

 private:
  static constexpr uint32_t kFresh = 4, kIndexMask = 3;
  std::array<T, 3> buffers_{};
  uint32_t back_ = 0;                  // writer's
  std::atomic<uint32_t> middle_{1};    // shared: index | kFresh
  uint32_t front_ = 2;                 // reader's
  std::atomic<uint32_t> replaced_{0};
};

}  // namespace dfgap
