#include "app/edge/stage_histograms.h"

#include <algorithm>

namespace dfgap::edge {

std::string_view timed_stage_name(TimedStage s) {
  switch (s) {
    case TimedStage::kCapture: return "capture";
    case TimedStage::kPreprocess: return "preprocess";
    case TimedStage::kSegmentation: return "segmentation";
    case TimedStage::kPose: return "pose";
    case TimedStage::kPublish: return "publish";
    case TimedStage::kFrame: return "frame";
    case TimedStage::kCount: break;
  }
  return "unknown";
}

void StageHistograms::add(Histogram& h, int64_t ns) {
  ns = std::max<int64_t>(ns, 0);
  const double s = double(ns) / 1e9;
  // Prometheus buckets are "less than or equal": a value on a bound belongs to that bound's bucket.
  const size_t b = size_t(std::lower_bound(kLatencyBucketsS.begin(), kLatencyBucketsS.end(), s) - kLatencyBucketsS.begin());
  h.buckets[b].fetch_add(1, std::memory_order_relaxed);
  h.sum_ns.fetch_add(ns, std::memory_order_relaxed);
}

void StageHistograms::observe(const StageTimes& t, int64_t frame_ns) {
  add(stages_[size_t(TimedStage::kCapture)], t.capture);
  add(stages_[size_t(TimedStage::kPreprocess)], t.preprocess);
  add(stages_[size_t(TimedStage::kSegmentation)], t.segmentation);
  add(stages_[size_t(TimedStage::kPose)], t.pose);
  add(stages_[size_t(TimedStage::kPublish)], t.publish);
  add(stages_[size_t(TimedStage::kFrame)], frame_ns);
}

std::array<HistogramCounts, kTimedStages> StageHistograms::read() const {
  std::array<HistogramCounts, kTimedStages> out;
  for (size_t i = 0; i < out.size(); ++i) {
    for (size_t b = 0; b < out[i].buckets.size(); ++b) {
      out[i].buckets[b] = stages_[i].buckets[b].load(std::memory_order_relaxed);
      out[i].count += out[i].buckets[b];
    }
    out[i].sum_s = double(stages_[i].sum_ns.load(std::memory_order_relaxed)) / 1e9;
  }
  return out;
}

}  // namespace dfgap::edge
