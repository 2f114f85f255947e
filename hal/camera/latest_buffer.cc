#include "hal/camera/latest_buffer.h"

#include <utility>

namespace dfgap::camera {

int LatestBuffer::offer(int index) {
  int displaced;
  {
    std::lock_guard lock(mutex_);
    displaced = std::exchange(ready_, index);
  }
  ready_cv_.notify_one();
  return displaced;
}

void LatestBuffer::fail() {
  {
    std::lock_guard lock(mutex_);
    failed_ = true;
  }
  ready_cv_.notify_one();
}

LatestBuffer::Take LatestBuffer::take(std::chrono::nanoseconds timeout, int& index) {
  std::unique_lock lock(mutex_);
  ready_cv_.wait_for(lock, timeout, [&] { return ready_ >= 0 || failed_; });
  if (ready_ >= 0) {
    index = std::exchange(ready_, -1);
    return Take::kReady;
  }
  return failed_ ? Take::kFailed : Take::kTimeout;
}

void LatestBuffer::reset() {
  std::lock_guard lock(mutex_);
  ready_ = -1;
  failed_ = false;
}

}  // namespace dfgap::camera
