#pragma once
// Latency histograms per stage of the loop (frame_result.h's StageTimes) and of the whole frame
// (capture to published), with fixed buckets, for /metrics. The publishing thread observes; any
// thread reads. Allocation-free and lock-free: plain atomic counters per bucket.
#include <array>
#include <atomic>
#include <cstdint>
#include <string_view>

#include "app/edge/frame_result.h"

namespace dfgap::edge {

enum class TimedStage { kCapture, kPreprocess, kSegmentation, kPose, kPublish, kFrame, kCount };
inline constexpr int kTimedStages = static_cast<int>(TimedStage::kCount);
std::string_view timed_stage_name(TimedStage s);  // "capture", ..., "frame"

// Upper bounds in seconds: sub-millisecond capture and publish up to a slow board's seconds-long model.
inline constexpr std::array<double, 16> kLatencyBucketsS{0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025,
                                                         0.05,   0.1,     0.25,   0.5,   1,      2.5,   5,     10};

struct HistogramCounts {
  std::array<uint64_t, kLatencyBucketsS.size() + 1> buckets{};  // per bucket, not cumulative; last: above every bound
  uint64_t count = 0;                                           // the buckets' sum
  double sum_s = 0;
};

class StageHistograms {
 public:
  void observe(const StageTimes& times, int64_t frame_ns);
  std::array<HistogramCounts, kTimedStages> read() const;

 private:
  struct Histogram {
    std::array<std::atomic<uint64_t>, kLatencyBucketsS.size() + 1> buckets{};
    std::atomic<int64_t> sum_ns{0};
  };
  static void add(Histogram& h, int64_t ns);
  std::array<Histogram, kTimedStages> stages_;
};

}  // namespace dfgap::edge
