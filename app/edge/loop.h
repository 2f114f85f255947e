#pragma once
// The frame loop: capture, inference and publishing on their own threads, handing preallocated
// FrameResults through a SlotPipeline (slot_pipeline.h). Capture grabs from the source, records
// the raw frame when asked and converts it to RGB; inference waits for a trigger when triggered,
// takes the newest frame (every frame, in order, for replay) and runs the model; publishing puts
// the parts on the PLC interface and hands the frame to the sink (replay: results and overlays).
// After warm-up no thread allocates on the frame path (loop_no_allocation_test.cc), the sink's
// own work aside.
#include <atomic>
#include <cstdint>
#include <functional>
#include <vector>

#include "app/edge/config.h"
#include "app/edge/frame_result.h"
#include "app/edge/log.h"
#include "app/edge/perception.h"
#include "app/edge/publisher.h"
#include "app/edge/slot_pipeline.h"
#include "hal/camera/frame_source.h"
#include "hal/camera/recorder.h"
#include "hal/camera/rgb_conversion.h"

namespace dfgap::edge {

struct LoopOptions {
  TriggerMode trigger = TriggerMode::kFreeRun;
  int trigger_timeout_ms = 2000;
  int frame_timeout_ms = 1000;
  bool every_frame = false;         // replay: no frame dropped, results in input order
  bool recorded_timestamps = false;  // replay: latency counts from when the frame was read, not recorded
  int slots = 5;                    // FrameResults in flight (2..8)
  int max_parts = 16;
  int stats_interval_s = 10;
  int repeat_interval_s = 10;
  size_t latency_window = 4096;     // latencies kept for the median / p99 (the newest)
};

struct LoopCounters {
  uint64_t captured = 0;     // frames from the source
  uint64_t processed = 0;    // through the model
  uint64_t published = 0;
  uint64_t dropped = 0;      // latest-frame policy, driver gaps and skips
  uint64_t failed = 0;       // conversions or model runs that failed
  uint64_t triggers = 0;     // accepted triggers taken by the loop
  uint64_t trigger_timeouts = 0;
  uint64_t parts = 0;        // parts found over all frames
};

// What the loop has done so far, as its publishing thread sees it on each of its passes.
struct LoopProgress {
  uint64_t captured = 0;          // frames from the source
  uint64_t capture_passes = 0;    // the capture thread back from the source: a frame, a timeout, a loss
  uint64_t processed = 0;         // through the model
  uint64_t inference_passes = 0;  // model runs (failed ones too) and trigger or frame waits that came back empty
  uint64_t published = 0;
  uint64_t dropped = 0;           // as LoopCounters::dropped
  uint64_t failed = 0;
  uint64_t triggers = 0;
  uint64_t trigger_timeouts = 0;
  uint64_t parts = 0;
  int last_frame_parts = 0;       // parts in the frame published last
  bool camera_lost = false;       // the source reported the camera lost and has not delivered since
  bool frame_in_model = false;    // the inference thread is running the model on a frame now
  bool capture_waits_for_slot = false;  // the capture thread holds a frame, every slot downstream
};

// Called on the publishing thread after each frame it publishes and, while none comes, at least
// every 100 ms: the service's health check hangs off it (service_health.h). Must not allocate.
using LoopPassHook = std::function<void(const LoopProgress&)>;

struct LatencySummary {
  size_t frames = 0;
  double median_ms = 0, p99_ms = 0;  // capture (or read) to published
};

// Median and nearest-rank p99 of latencies in ns.
LatencySummary summarize_latencies(std::vector<int64_t> ns);

// Called on the publishing thread for each frame after the PLC has it.
using ResultSink = std::function<void(const FrameResult&)>;

class EdgeLoop {
 public:
  // recorder may be null. Every reference must outlive the loop.
  EdgeLoop(const LoopOptions& options, camera::FrameSource& source, camera::RgbConverter& converter,
           Perception& perception, Publisher& publisher, plc::PlcHandshake& plc, camera::Recorder* recorder,
           ResultSink sink);

  // Runs until `stop` is set or the source ends, then joins its threads; the frame in the model
  // when stop comes is finished, none after it is started. Error: a thread failed to start.
  Status run(const std::atomic<bool>& stop);

  // Before run().
  void set_pass_hook(LoopPassHook hook) { pass_hook_ = std::move(hook); }

  LoopCounters counters() const;
  LatencySummary latency() const;  // after run()
  std::vector<int64_t> latencies() const;  // the kept ones (the newest latency_window), ns

 private:
  // The source asked in slices of kStopSliceMs so that a stop is heard within one slice, however
  // long frame_timeout_ms is; kTimeout only once frame_timeout_ms has passed without a frame.
  camera::Grab grab(const std::atomic<bool>& stop, camera::Frame& frame);
  static constexpr int64_t kStopSliceMs = 200;
  void capture_thread(const std::atomic<bool>& stop);
  void inference_thread(const std::atomic<bool>& stop);
  void publish_thread();
  void log_stats(const FrameResult& r);
  plc::LoopDiagnostics diagnostics() const;
  LoopProgress progress(int last_frame_parts) const;

  const LoopOptions options_;
  camera::FrameSource& source_;
  camera::RgbConverter& converter_;
  Perception& perception_;
  Publisher& publisher_;
  plc::PlcHandshake& plc_;
  camera::Recorder* recorder_;
  ResultSink sink_;
  LoopPassHook pass_hook_;
  RepeatLimiter repeats_;
  SlotPipeline pipeline_;
  std::vector<FrameResult> slots_;
  std::vector<int64_t> latencies_;  // ring, preallocated
  size_t latency_count_ = 0;
  int64_t next_stats_ns_ = 0;
  std::atomic<uint64_t> captured_{0}, capture_passes_{0}, processed_{0}, published_{0}, failed_{0}, triggers_{0},
      trigger_timeouts_{0}, parts_{0}, inference_passes_{0};
  std::atomic<bool> in_model_{false}, capture_waits_for_slot_{false};
  std::atomic<bool> camera_lost_{false};
  std::atomic<uint64_t> source_dropped_{0}, source_skipped_{0};  // the source's, copied by capture
};

}  // namespace dfgap::edge
