#include "app/edge/status_feed.h"

#include <algorithm>

namespace dfgap::edge {
namespace {

StatusFrame empty_frame(int width, int height, int max_parts) {
  StatusFrame f;
  f.frame = make_frame_result(width, height, max_parts);
  return f;
}

}  // namespace

StatusFeed::StatusFeed(int width, int height, int max_parts) : frames_(empty_frame(width, height, max_parts)) {}

void copy_frame(const FrameResult& from, FrameResult& to) {
  to.sequence = from.sequence;
  to.t_capture = from.t_capture;
  to.t_capture_unix_ms = from.t_capture_unix_ms;
  to.trigger_id = from.trigger_id;
  to.width = from.width;
  to.height = from.height;
  const size_t plane = size_t(from.width) * size_t(from.height);
  // A frame of another size or more parts than to holds is cut to what fits, never reallocated.
  const int fits = int(std::min(to.masks.size() / std::max<size_t>(plane, 1), size_t(plc::kMaxPartsCap)));
  to.count = std::clamp(from.count, 0, fits);
  to.parts = from.parts;
  to.times = from.times;
  std::copy_n(from.rgb.begin(), std::min(from.rgb.size(), to.rgb.size()), to.rgb.begin());
  std::copy_n(from.masks.begin(), std::min(size_t(to.count) * plane, from.masks.size()), to.masks.begin());
}

void StatusFeed::on_frame(const FrameResult& r, const plc::ResultSnapshot& published, int64_t now_ns) {
  const int64_t latency = now_ns - r.t_capture;
  histograms_.observe(r.times, latency);
  const uint64_t ordinal = ++ordinal_;
  frames_.put_with([&](StatusFrame& f) {
    copy_frame(r, f.frame);
    f.result = published;
    f.latency_ns = latency;
    f.t_published_ns = now_ns;
    f.ordinal = ordinal;
  });
  last_frame_ns_.store(now_ns, std::memory_order_relaxed);
}

void StatusFeed::on_pass(const LoopProgress& p) {
  current_.captured = p.captured;
  current_.processed = p.processed;
  current_.published = p.published;
  current_.dropped = p.dropped;
  current_.failed = p.failed;
  current_.parts = p.parts;
  current_.triggers = p.triggers;
  current_.trigger_timeouts = p.trigger_timeouts;
  camera_lost_ = p.camera_lost;
}

void StatusFeed::next_loop() {
  const auto fold = [](std::atomic<uint64_t>& total, std::atomic<uint64_t>& now) { total += now.exchange(0); };
  fold(earlier_.captured, current_.captured);
  fold(earlier_.processed, current_.processed);
  fold(earlier_.published, current_.published);
  fold(earlier_.dropped, current_.dropped);
  fold(earlier_.failed, current_.failed);
  fold(earlier_.parts, current_.parts);
  fold(earlier_.triggers, current_.triggers);
  fold(earlier_.trigger_timeouts, current_.trigger_timeouts);
}

StatusCounters StatusFeed::counters() const {
  StatusCounters c;
  c.captured = earlier_.captured + current_.captured;
  c.processed = earlier_.processed + current_.processed;
  c.published = earlier_.published + current_.published;
  c.dropped = earlier_.dropped + current_.dropped;
  c.failed = earlier_.failed + current_.failed;
  c.parts = earlier_.parts + current_.parts;
  c.triggers = earlier_.triggers + current_.triggers;
  c.trigger_timeouts = earlier_.trigger_timeouts + current_.trigger_timeouts;
  c.camera_lost = camera_lost_;
  c.ended = ended_;
  c.last_frame_ns = last_frame_ns_.load(std::memory_order_relaxed);
  return c;
}

}  // namespace dfgap::edge
