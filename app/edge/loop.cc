#include "app/edge/loop.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include <spdlog/spdlog.h>

#include "app/edge/clock.h"

namespace dfgap::edge {

using std::chrono::milliseconds;

EdgeLoop::EdgeLoop(const LoopOptions& options, camera::FrameSource& source, camera::RgbConverter& converter,
                   Perception& perception, Publisher& publisher, plc::PlcHandshake& plc, camera::Recorder* recorder,
                   ResultSink sink)
    : options_(options),
      source_(source),
      converter_(converter),
      perception_(perception),
      publisher_(publisher),
      plc_(plc),
      recorder_(recorder),
      sink_(std::move(sink)),
      repeats_(options.repeat_interval_s),
      pipeline_(std::clamp(options.slots, 2, SlotPipeline::kMaxSlots), !options.every_frame) {
  const camera::FrameFormat f = source_.format();
  for (int i = 0; i < std::clamp(options.slots, 2, SlotPipeline::kMaxSlots); ++i)
    slots_.push_back(make_frame_result(int(f.width), int(f.height), options.max_parts));
  latencies_.assign(std::max<size_t>(options.latency_window, 1), 0);
}

LoopCounters EdgeLoop::counters() const {
  LoopCounters c;
  c.captured = captured_;
  c.processed = processed_;
  c.published = published_;
  c.dropped = pipeline_.dropped() + source_dropped_ + source_skipped_;
  c.failed = failed_;
  c.triggers = triggers_;
  c.trigger_timeouts = trigger_timeouts_;
  c.parts = parts_;
  return c;
}

plc::LoopDiagnostics EdgeLoop::diagnostics() const {
  const LoopCounters c = counters();
  plc::LoopDiagnostics d;
  d.frames = static_cast<uint32_t>(c.processed);
  d.dropped = static_cast<uint32_t>(c.dropped + c.failed);
  return d;
}

LoopProgress EdgeLoop::progress(int last_frame_parts) const {
  LoopProgress p;
  p.captured = captured_;
  p.capture_passes = capture_passes_;
  p.processed = processed_;
  p.inference_passes = inference_passes_;
  p.published = published_;
  p.dropped = pipeline_.dropped() + source_dropped_ + source_skipped_;
  p.failed = failed_;
  p.triggers = triggers_;
  p.trigger_timeouts = trigger_timeouts_;
  p.parts = parts_;
  p.last_frame_parts = last_frame_parts;
  p.camera_lost = camera_lost_;
  p.frame_in_model = in_model_;
  p.capture_waits_for_slot = capture_waits_for_slot_;
  return p;
}

LatencySummary summarize_latencies(std::vector<int64_t> v) {
  LatencySummary s;
  const size_t n = v.size();
  s.frames = n;
  if (n == 0) return s;
  std::sort(v.begin(), v.end());
  s.median_ms = n % 2 ? double(v[n / 2]) / 1e6 : double(v[n / 2 - 1] + v[n / 2]) / 2e6;
  s.p99_ms = double(v[std::min(n - 1, size_t(std::ceil(0.99 * double(n))) - 1)]) / 1e6;
  return s;
}

std::vector<int64_t> EdgeLoop::latencies() const {
  const size_t n = std::min(latency_count_, latencies_.size());
  return std::vector<int64_t>(latencies_.begin(), latencies_.begin() + static_cast<std::ptrdiff_t>(n));
}

LatencySummary EdgeLoop::latency() const { return summarize_latencies(latencies()); }

camera::Grab EdgeLoop::grab(const std::atomic<bool>& stop, camera::Frame& frame) {
  const int64_t deadline = monotonic_ns() + int64_t{options_.frame_timeout_ms} * 1000000;
  for (;;) {
    const int64_t left_ms = (deadline - monotonic_ns()) / 1000000;
    const camera::Grab g = source_.next(milliseconds(std::clamp<int64_t>(left_ms, 1, kStopSliceMs)), frame);
    ++capture_passes_;
    if (g != camera::Grab::kTimeout || stop || monotonic_ns() >= deadline) return g;
  }
}

void EdgeLoop::capture_thread(const std::atomic<bool>& stop) {
  camera::Frame frame;
  bool lost = false;
  while (!stop) {
    const camera::Grab g = grab(stop, frame);
    const camera::SourceStats st = source_.stats();
    source_dropped_ = st.dropped;
    source_skipped_ = st.skipped;
    if (g == camera::Grab::kEnd) break;
    uint64_t held = 0;
    if (g == camera::Grab::kTimeout) {
      // While lost the PLC's CLEAR_ERROR does not make the camera come back: the error returns
      // (docs/modbus.md). A timeout then is the reopen's back-off, not news worth a line.
      if (lost) {
        if (plc_.status().error_code == uint16_t(plc::ErrorCode::kNone)) plc_.set_error(plc::ErrorCode::kCameraLost);
      } else if (repeats_.should_log(Event::kCameraTimeout, held)) {
        spdlog::warn("camera: no frame within {} ms ({} more since the last report)", options_.frame_timeout_ms, held);
      }
      continue;
    }
    if (g == camera::Grab::kLost) {
      spdlog::error("camera: {} lost; not online, error 1 (camera lost) until it is back; reopening",
                    source_.description());
      plc_.set_error(plc::ErrorCode::kCameraLost);
      plc_.set_online(false);
      lost = true;
      camera_lost_ = true;
      continue;
    }
    if (lost) {
      spdlog::info("camera: {} back; online", source_.description());
      if (plc_.status().error_code == uint16_t(plc::ErrorCode::kCameraLost)) plc_.set_error(plc::ErrorCode::kNone);
      plc_.set_online(true);
      lost = false;
      camera_lost_ = false;
    }
    const int64_t t_got = monotonic_ns();
    if (recorder_)
      if (Status s = recorder_->write(frame); !s && repeats_.should_log(Event::kRecordFailed, held))
        spdlog::error("recorder: {} ({} more since the last report)", s.error().message, held);
    capture_waits_for_slot_ = true;
    const int slot = pipeline_.acquire();
    capture_waits_for_slot_ = false;
    if (slot < 0) continue;  // stopped, or every slot downstream: this frame is dropped
    FrameResult& r = slots_[size_t(slot)];
    if (Status s = converter_.convert(frame, r.rgb); !s) {
      ++failed_;
      if (repeats_.should_log(Event::kFrameFailed, held))
        spdlog::warn("frame {}: {} ({} more since the last report)", frame.sequence, s.error().message, held);
      pipeline_.put(slot, Stage::kFree);
      continue;
    }
    r.sequence = frame.sequence;
    r.t_capture = options_.recorded_timestamps ? t_got : frame.t_monotonic.count();
    r.t_capture_unix_ms = unix_ms_at(r.t_capture);
    r.trigger_id = 0;
    r.count = 0;
    r.times = StageTimes{};
    r.times.capture = monotonic_ns() - t_got;
    ++captured_;
    pipeline_.put(slot, Stage::kCaptured);
  }
  pipeline_.finish(Stage::kCaptured);
}

void EdgeLoop::inference_thread(const std::atomic<bool>& stop) {
  const bool triggered = options_.trigger != TriggerMode::kFreeRun;
  while (!stop) {
    uint32_t trigger_id = 0;
    int64_t t_trigger = 0;
    if (triggered) {
      const std::optional<uint32_t> t = plc_.wait_trigger(milliseconds(100));
      if (!t) {
        ++inference_passes_;
        if (pipeline_.drained(Stage::kCaptured)) break;
        continue;
      }
      trigger_id = *t;
      t_trigger = monotonic_ns();
      ++triggers_;
    }
    int slot = -1;
    while (!stop) {
      slot = pipeline_.take(Stage::kCaptured, milliseconds(100));
      if (slot >= 0 && triggered && slots_[size_t(slot)].t_capture < t_trigger) {
        pipeline_.put(slot, Stage::kFree);  // taken before the trigger: wait for a newer frame
        slot = -1;
        continue;
      }
      if (slot >= 0 || pipeline_.drained(Stage::kCaptured)) break;
      ++inference_passes_;  // back from an empty wait: alive, though the camera sends nothing
      if (triggered && monotonic_ns() - t_trigger > int64_t{options_.trigger_timeout_ms} * 1000000) break;
    }
    if (slot < 0) {
      if (triggered) {
        plc_.abort_trigger(plc::ErrorCode::kTriggerTimeout);
        ++trigger_timeouts_;
        uint64_t held = 0;
        if (repeats_.should_log(Event::kTriggerTimeout, held))
          spdlog::warn("trigger {}: no frame within {} ms ({} more since the last report)", trigger_id,
                       options_.trigger_timeout_ms, held);
      }
      if (stop || pipeline_.drained(Stage::kCaptured)) break;
      continue;
    }
    FrameResult& r = slots_[size_t(slot)];
    r.trigger_id = trigger_id;
    in_model_ = true;
    const Status ran = perception_.run(r.rgb, r);
    in_model_ = false;
    ++inference_passes_;
    if (Status s = ran; !s) {
      ++failed_;
      if (triggered) plc_.abort_trigger(plc::ErrorCode::kFrameFailed);
      uint64_t held = 0;
      if (repeats_.should_log(Event::kModelFailed, held))
        spdlog::error("frame {}: {} ({} more since the last report)", r.sequence, s.error().message, held);
      pipeline_.put(slot, Stage::kFree);
      continue;
    }
    ++processed_;
    parts_ += static_cast<uint64_t>(r.count);
    pipeline_.put(slot, Stage::kInferred);
  }
  pipeline_.finish(Stage::kInferred);
}

void EdgeLoop::log_stats(const FrameResult& r) {
  const auto ms = [](int64_t ns) { return double(ns) / 1e6; };
  spdlog::debug("frame {}: {} parts; ms capture {:.2f} preprocess {:.2f} segmentation {:.1f} pose {:.1f} publish {:.2f}",
                r.sequence, r.count, ms(r.times.capture), ms(r.times.preprocess), ms(r.times.segmentation),
                ms(r.times.pose), ms(r.times.publish));
  if (options_.stats_interval_s <= 0) return;
  const int64_t now = monotonic_ns();
  if (now < next_stats_ns_) return;
  next_stats_ns_ = now + int64_t{options_.stats_interval_s} * 1000000000;
  const LoopCounters c = counters();
  uint16_t missed[2] = {0, 0};
  plc_.read(plc::reg::kMissedTriggers, 2, missed);
  spdlog::info("frames {} (dropped {}, failed {}), parts {}, triggers {} (missed {}, timed out {}); last frame ms: "
               "capture {:.2f} preprocess {:.2f} segmentation {:.1f} pose {:.1f} publish {:.2f}",
               c.processed, c.dropped, c.failed, c.parts, c.triggers,
               plc_.map().get_u32(std::span<const uint16_t>(missed, 2), 0), c.trigger_timeouts, ms(r.times.capture),
               ms(r.times.preprocess), ms(r.times.segmentation), ms(r.times.pose), ms(r.times.publish));
}

void EdgeLoop::publish_thread() {
  int last_frame_parts = 0;
  for (;;) {
    const int slot = pipeline_.take(Stage::kInferred, milliseconds(100));
    if (slot < 0) {
      if (pipeline_.drained(Stage::kInferred)) break;
      if (pass_hook_) pass_hook_(progress(last_frame_parts));
      continue;
    }
    FrameResult& r = slots_[size_t(slot)];
    publisher_.publish(r, diagnostics());
    latencies_[latency_count_ % latencies_.size()] = monotonic_ns() - r.t_capture;
    ++latency_count_;
    ++published_;
    last_frame_parts = r.count;
    log_stats(r);
    if (sink_) sink_(r);
    pipeline_.put(slot, Stage::kFree);
    if (pass_hook_) pass_hook_(progress(last_frame_parts));
  }
}

Status EdgeLoop::run(const std::atomic<bool>& stop) {
  next_stats_ns_ = monotonic_ns() + int64_t{options_.stats_interval_s} * 1000000000;
  std::atomic<bool> done{false};
  std::thread publisher([this] { publish_thread(); });
  std::thread inference([this, &stop] { inference_thread(stop); });
  std::thread capture([this, &stop, &done] {
    capture_thread(stop);
    done = true;
  });
  // The capture thread may wait for a free slot (every frame) when the stop comes: wake it.
  while (!stop && !done) std::this_thread::sleep_for(milliseconds(20));
  if (stop) pipeline_.stop();
  capture.join();
  inference.join();
  publisher.join();
  return Status::Ok();
}

}  // namespace dfgap::edge
