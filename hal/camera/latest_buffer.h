#pragma once
// The latest-frame hand-off between a source's capture thread and the loop, by buffer index.
// The capture thread offers each completed buffer and gets back the one it displaced (an older
// frame the loop never took) to requeue at once: the driver's queue stays full however slow the
// loop is, and the loop only ever takes the newest frame. No allocation; a mutex and a condition
// variable, held for a swap.
#include <chrono>
#include <condition_variable>
#include <mutex>

namespace dfgap::camera {

class LatestBuffer {
 public:
  enum class Take { kReady, kTimeout, kFailed };

  // Capture thread: index is the newest frame. Returns the index it displaced, or -1.
  int offer(int index);
  // Capture thread: the device is gone; take() says so until reset().
  void fail();
  // Loop: waits up to timeout for a frame not taken yet.
  Take take(std::chrono::nanoseconds timeout, int& index);
  // Loop, with the capture thread stopped: back to empty (after a reopen).
  void reset();

 private:
  std::mutex mutex_;
  std::condition_variable ready_cv_;
  int ready_ = -1;
  bool failed_ = false;
};

}  // namespace dfgap::camera
