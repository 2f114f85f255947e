#include "hal/camera/frame.h"

#include <time.h>

#include <cassert>

namespace dfgap::camera {

std::chrono::nanoseconds monotonic_now() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::chrono::seconds(ts.tv_sec) + std::chrono::nanoseconds(ts.tv_nsec);
}

FramePool::FramePool(size_t count, size_t bytes) : bytes_(bytes), buffers_(count), free_(count), free_top_(count) {
  for (size_t i = 0; i < count; ++i) {
    buffers_[i].resize(bytes);
    free_[i] = static_cast<int>(count - 1 - i);  // slot 0 is handed out first
  }
}

int FramePool::acquire() {
  if (free_top_ == 0) return -1;
  return free_[--free_top_];
}

void FramePool::release(int index) {
  assert(index >= 0 && static_cast<size_t>(index) < buffers_.size() && free_top_ < free_.size());
  free_[free_top_++] = index;
}

}  // namespace dfgap::camera
