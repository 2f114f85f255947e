#pragma once
// A camera that may be missing when the service starts, or go away later and come back: while it
// is not there next() reports the loss once and then waits out its timeout, trying to open it again
// with exponential back-off; a source that reports itself lost is closed and opened afresh the
// same way. So the process lives through any camera loss, and the PLC hears of it through the
// loop (ERROR_CODE 1) instead of through a refused connection. Works for every camera the opener
// can make (V4L2 and libcamera alike: libcamera's own source never recovers from a loss).
#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include "common/result.h"
#include "hal/camera/frame_source.h"

namespace dfgap::camera {

struct ReopeningConfig {
  std::function<Result<std::unique_ptr<FrameSource>>()> open;  // opens the camera once
  std::string name;        // for messages while it is not open ("v4l2:/dev/video0")
  FrameFormat format;      // the configured one: what the opener insists on, so the loop's buffers fit
  std::chrono::milliseconds reopen_first{100};
  std::chrono::milliseconds reopen_max{2000};
  LogFn log = stderr_log();
};

class ReopeningSource : public FrameSource {
 public:
  // first: the camera as opened at start, or null when it was not there.
  ReopeningSource(ReopeningConfig config, std::unique_ptr<FrameSource> first);

  FrameFormat format() const override { return config_.format; }
  Grab next(std::chrono::milliseconds timeout, Frame& frame) override;
  SourceStats stats() const override;
  std::string description() const override;

 private:
  Grab reopen(std::chrono::milliseconds timeout);

  const ReopeningConfig config_;
  std::unique_ptr<FrameSource> inner_;  // the capture thread's; swapped under mutex_
  bool loss_reported_ = false;
  std::chrono::milliseconds backoff_{};
  std::chrono::steady_clock::time_point next_attempt_{};
  std::string last_error_;
  std::string last_description_;  // of the source lost last: messages about its loss name it
  mutable std::mutex mutex_;  // inner_ against stats() and description() from other threads
  SourceStats closed_;        // counters of the sources closed so far, and the losses and reopens
};

}  // namespace dfgap::camera
