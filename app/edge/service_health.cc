#include "app/edge/service_health.h"

#include <algorithm>
#include <cinttypes>
#include <cstdio>

namespace dfgap::edge {
namespace {

const char* error_text(uint16_t code) {
  switch (plc::ErrorCode(code)) {
    case plc::ErrorCode::kNone: return "none";
    case plc::ErrorCode::kCameraLost: return "camera lost";
    case plc::ErrorCode::kFrameFailed: return "a frame failed";
    case plc::ErrorCode::kModelFailed: return "the model failed";
    case plc::ErrorCode::kTriggerTimeout: return "trigger timed out";
    case plc::ErrorCode::kConfig: return "configuration";
    case plc::ErrorCode::kTriggerInput: return "GPIO trigger input failed";
  }
  return "unknown";
}

uint16_t heartbeat_of(const plc::PlcHandshake& plc) {
  uint16_t word = 0;
  plc.read(plc::reg::kHeartbeat, 1, &word);
  return word;
}

}  // namespace

ServiceHealth::ServiceHealth(const ServiceNotifier& notifier, const plc::PlcHandshake& plc,
                             const HealthOptions& options, const std::atomic<bool>& stop)
    : notifier_(notifier),
      plc_(plc),
      options_(options),
      stop_(stop),
      interval_ns_(notifier.keepalive_interval_ns() > 0 ? notifier.keepalive_interval_ns()
                                                         : options.status_interval_ns) {}

const char* ServiceHealth::stall_reason(const LoopProgress& p, uint16_t heartbeat) const {
  if (options_.triggered && options_.trigger_input_failed && options_.trigger_input_failed())
    return "GPIO trigger input failed";
  // The loop's own threads, not the camera: a camera that is lost or silent is the PLC's to see
  // (ERROR_CODE), and a restart would not bring it back sooner than the in-process reopen.
  // Waiting for a free slot (replay's every-frame mode) is waiting for the model, judged below.
  if (p.capture_passes == base_.capture_passes && !p.capture_waits_for_slot)
    return "the capture thread is stuck in the camera";
  const bool frames = p.captured != base_.captured;
  if (frames && !options_.triggered) {
    if (p.processed == base_.processed) return "no frame through the model";
  } else if (p.inference_passes == base_.inference_passes) {
    // A frame slower through the model than the interval is not a stuck thread.
    return frames || p.frame_in_model ? "no frame through the model" : "the inference thread is stuck";
  }
  // A heartbeat slower than the keep-alives cannot be judged between two of them.
  if (int64_t{options_.heartbeat_ms} * 2'000'000 <= interval_ns_ && heartbeat == base_heartbeat_)
    return "PLC interface: heartbeat stopped";
  return "";
}

void ServiceHealth::on_pass(const LoopProgress& p, int64_t now_ns) {
  if (!notifier_.enabled() || stopping_) return;
  char status[256];
  if (stop_) {
    stopping_ = true;
    std::snprintf(status, sizeof status, "stopping: %" PRIu64 " frames, outputs going safe", p.processed);
    notifier_.stopping(status);
    return;
  }
  if (!ready_) {
    // A camera missing at start is waited for in-process, serving the PLC meanwhile.
    if (p.captured == 0 && !p.camera_lost) return;
    ready_ = true;
    base_ = p;
    base_heartbeat_ = heartbeat_of(plc_);
    base_ns_ = last_status_ns_ = now_ns;
    notifier_.ready(p.captured ? "serving: the camera streams, the model is loaded"
                               : "serving without a camera: it is not there; error 1 (camera lost) until it comes");
    return;
  }
  if (now_ns - base_ns_ < interval_ns_) return;
  const uint16_t heartbeat = heartbeat_of(plc_);
  const char* stalled = stall_reason(p, heartbeat);
  const double seconds = double(now_ns - base_ns_) / 1e9;
  if (*stalled) {
    // Checked again on every pass, so the keep-alive goes as soon as progress resumes; the
    // status line says why at most once an interval.
    if (now_ns - last_status_ns_ < interval_ns_) return;
    last_status_ns_ = now_ns;
    std::snprintf(status, sizeof status, "stalled for %.0f s: %s; last error: %s", seconds, stalled,
                  error_text(plc_.status().error_code));
    notifier_.status(status);
    return;
  }
  if (p.camera_lost || p.captured == base_.captured)
    std::snprintf(status, sizeof status,
                  "serving without a camera (%s); %" PRIu64 " frames in all; last error: %s",
                  p.camera_lost ? "lost, reopening it" : "no frame since the last report", p.processed,
                  error_text(plc_.status().error_code));
  else
    std::snprintf(status, sizeof status,
                  "serving: %.2f frames/s, %d parts in the last frame, %" PRIu64 " frames, %" PRIu64
                  " parts in all; last error: %s",
                  double(p.processed - base_.processed) / std::max(seconds, 1e-9), p.last_frame_parts, p.processed,
                  p.parts, error_text(plc_.status().error_code));
  if (notifier_.keepalive_interval_ns() > 0) {
    notifier_.keepalive(status);
    ++keepalives_;
  } else {
    notifier_.status(status);
  }
  base_ = p;
  base_heartbeat_ = heartbeat;
  base_ns_ = last_status_ns_ = now_ns;
}

}  // namespace dfgap::edge
