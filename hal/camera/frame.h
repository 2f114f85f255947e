#pragma once
// A frame is borrowed, never owned: its bytes live in the source's pool (a driver's mmap buffer,
// a libcamera buffer, a replay buffer) and stay valid until the next call to the source. Nothing
// on the frame path allocates: pools are sized when the source is set up.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "hal/camera/pixel_format.h"

namespace dfgap::camera {

struct Frame {
  std::span<const uint8_t> data;  // the bytes used (a compressed frame's own length)
  FrameFormat format;
  uint64_t sequence = 0;                  // the driver's count: a gap is a dropped frame
  std::chrono::nanoseconds t_monotonic{}; // CLOCK_MONOTONIC when the source took it from the driver
  std::chrono::nanoseconds t_driver{};    // the driver's timestamp (V4L2 buffer / libcamera metadata)
  uint32_t buffer_index = 0;              // the pool slot holding the bytes
};

std::chrono::nanoseconds monotonic_now();

// A fixed set of equally sized buffers, allocated once. acquire() and release() never allocate:
// the free list is a preallocated stack of indices.
class FramePool {
 public:
  FramePool(size_t count, size_t bytes);
  size_t count() const { return buffers_.size(); }
  size_t bytes() const { return bytes_; }
  // A free slot's index, or -1 when every slot is out.
  int acquire();
  void release(int index);
  std::span<uint8_t> buffer(int index) { return buffers_[static_cast<size_t>(index)]; }
  size_t free_count() const { return free_top_; }

 private:
  size_t bytes_;
  std::vector<std::vector<uint8_t>> buffers_;
  std::vector<int> free_;
  size_t free_top_ = 0;
};

}  // namespace dfgap::camera
