#pragma once
// The one interface the loop grabs frames through: V4L2, libcamera and replay all implement it.
// next() hands out the newest frame and keeps it valid until the following call, when its buffer
// goes back to the source (to the driver's queue for the cameras).
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>

#include "hal/camera/frame.h"

namespace dfgap::camera {

enum class Grab {
  kFrame,    // frame is filled in
  kTimeout,  // nothing within the timeout (or a lost camera not back yet)
  kEnd,      // a replay reached its end
  kLost,     // the camera went away (once per loss; it is reopened with back-off on later calls)
};

struct SourceStats {
  uint64_t delivered = 0;
  uint64_t dropped = 0;   // by the driver: gaps in its sequence numbers
  uint64_t skipped = 0;   // by the latest-frame policy: newer frames were ready, these went back unseen
  uint64_t rejected = 0;  // bad input reported and passed over (corrupt records, wrong sizes, driver errors)
  uint64_t lost = 0;      // device losses
  uint64_t reopened = 0;  // successful reopens after a loss
};

// Where a source reports what the loop should hear about once (a loss, a skipped record). The
// default writes a line to stderr.
using LogFn = std::function<void(const std::string& line)>;
LogFn stderr_log();

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual FrameFormat format() const = 0;
  virtual Grab next(std::chrono::milliseconds timeout, Frame& frame) = 0;
  virtual SourceStats stats() const = 0;
  virtual std::string description() const = 0;
};

}  // namespace dfgap::camera
