#pragma once
// Logging with levels (spdlog, to stderr, which journald takes from a systemd service): one line
// per event worth a human's attention. Events that can repeat every frame (a camera timeout, a
// failed frame) go through RepeatLimiter: the first is logged, then at most one per interval with
// the number held back.
#include <array>
#include <atomic>
#include <cstdint>
#include <string>

#include "common/result.h"

namespace dfgap::edge {

// level: trace, debug, info, warn, error, off.
Status setup_logging(const std::string& level);

enum class Event : uint8_t { kCameraTimeout, kCameraLost, kFrameFailed, kModelFailed, kTriggerTimeout,
                             kRecordFailed, kCount };

class RepeatLimiter {
 public:
  explicit RepeatLimiter(int interval_s);
  // Thread-safe, allocation-free. true: log this one; suppressed says how many were held back
  // since the previous logged one.
  bool should_log(Event e, uint64_t& suppressed);

 private:
  struct Slot {
    std::atomic<int64_t> last_ns{INT64_MIN};
    std::atomic<uint64_t> held{0};
  };
  const int64_t interval_ns_;
  std::array<Slot, static_cast<size_t>(Event::kCount)> slots_;
};

}  // namespace dfgap::edge
