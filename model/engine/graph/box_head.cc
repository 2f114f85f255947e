#include "model/engine/graph/box_head.h"

#include <algorithm>
#include <cstddef>
#include <cstring>

#include "model/engine/detect/proposals.h"
#include "model/engine/graph/live_rows.h"
#include "model/engine/graph/roi_pool.h"

namespace dfgap::engine::graph {
namespace {

constexpr int kBoxPooled = 7;               // seg_net.py's box_pool output_size
constexpr double kBoxNmsThreshold = 0.5;    // seg_net.py's RoIHeads nms_thresh

Result<int> positive_int(const nlohmann::json& seg, const char* key) {
  if (!seg.contains(key) || !seg[key].is_number_integer() || seg[key].get<int64_t>() <= 0)
    return Error{std::string("config seg.") + key + ": needs a positive integer"};
  return seg[key].get<int>();
}

}  // namespace

Result<Detections> add_box_head(Layers& l, const nlohmann::json& seg, std::span<const TensorId> levels,
                                const RpnOutputs& rpn, std::optional<float> score_threshold) {
  Result<int> size = positive_int(seg, "image_size");
  if (!size) return size.error();
  Result<int> max_det = positive_int(seg, "detections_per_image");
  if (!max_det) return max_det.error();
  if (!score_threshold) {
    if (!seg.contains("score_threshold") || !seg["score_threshold"].is_number())
      return Error{"config seg.score_threshold: needs a number"};
    score_threshold = seg["score_threshold"].get<float>();
  }
  const std::string m = "seg.roi_heads.";
  Result<TensorId> rois = add_roi_pool(l, "seg.det.box_roi_align", levels, *size, rpn.boxes, rpn.count, kBoxPooled);
  if (!rois) return rois.error();
  const Shape rs = l.graph.shape(*rois);
  const int64_t rows = rs[0], channels = rs[3], per_roi = kBoxPooled * kBoxPooled * channels;

  Result<DenseWeights> fc6 = dense_weights(l, m + "box_head.fc6", 2);
  if (!fc6) return fc6.error();
  if (fc6->weight.shape[1] != per_roi)
    return Error{m + "box_head.fc6.weight: needs " + std::to_string(per_roi) + " inputs (" + std::to_string(channels) +
                 " x 7 x 7)"};
  // TwoMLPHead flattens each RoI as (C, 7, 7); RoIAlign here writes (7, 7, C): the columns are
  // reordered once, so the step reads the NHWC RoI as it is (an int8 weight the same way: its
  // scales are per row, which the reordering keeps).
  const int64_t hidden = fc6->weight.shape[0];
  const size_t elem = dtype_size(fc6->weight.dtype);
  auto* w6 = reinterpret_cast<std::byte*>(l.graph.weights((static_cast<size_t>(hidden * per_roi) * elem + 3) / 4));
  const auto* src = fc6->weight.as<const std::byte>();
  fc6->columns_from_file.resize(static_cast<size_t>(per_roi));
  for (int64_t c = 0; c < channels; ++c)
    for (int64_t p = 0; p < kBoxPooled * kBoxPooled; ++p)
      fc6->columns_from_file[static_cast<size_t>(p * channels + c)] = static_cast<int32_t>(c * kBoxPooled * kBoxPooled + p);
  for (int64_t o = 0; o < hidden; ++o)
    for (int64_t j = 0; j < per_roi; ++j)
      std::memcpy(w6 + (o * per_roi + j) * elem, src + (o * per_roi + fc6->columns_from_file[static_cast<size_t>(j)]) * elem, elem);
  fc6->weight.data = w6;
  Result<TensorId> h6 = live_rows_linear(l, "seg.det.fc6", *fc6, *rois, rpn.count, true);
  if (!h6) return h6.error();
  Result<DenseWeights> fc7 = dense_weights(l, m + "box_head.fc7", 2);
  if (!fc7) return fc7.error();
  Result<TensorId> h7 = live_rows_linear(l, "seg.det.fc7", *fc7, *h6, rpn.count, true);
  if (!h7) return h7.error();
  Result<DenseWeights> cls = dense_weights(l, m + "box_predictor.cls_score", 2);
  if (!cls) return cls.error();
  Result<TensorId> logits = live_rows_linear(l, "seg.det.cls_score", *cls, *h7, rpn.count, false);
  if (!logits) return logits.error();
  Result<DenseWeights> reg = dense_weights(l, m + "box_predictor.bbox_pred", 2);
  if (!reg) return reg.error();
  Result<TensorId> deltas = live_rows_linear(l, "seg.det.bbox_pred", *reg, *h7, rpn.count, false);
  if (!deltas) return deltas.error();
  const int64_t classes = l.graph.shape(*logits)[1];
  if (classes < 2 || l.graph.shape(*deltas)[1] != 4 * classes)
    return Error{m + "box_predictor: bbox_pred needs 4 outputs per cls_score class (" + std::to_string(classes) + ")"};

  detect::DetectionConfig cfg;
  cfg.num_classes = static_cast<int>(classes);
  cfg.score_threshold = *score_threshold;
  cfg.nms_threshold = kBoxNmsThreshold;
  cfg.max_detections = *max_det;
  detect::ScratchCarver counter;
  (void)detect::DetectionScratch::carve(counter, static_cast<int>(rows), cfg.num_classes);
  const size_t scratch_bytes = counter.used() + alignof(std::max_align_t);
  const TensorId scratch = l.graph.tensor("seg.det.scratch", Shape{static_cast<int64_t>(scratch_bytes)}, DType::kU8);
  Detections out{};
  out.boxes = l.graph.tensor("seg.det.boxes", Shape{*max_det, 4});
  out.scores = l.graph.tensor("seg.det.scores", Shape{*max_det});
  out.labels = l.graph.tensor("seg.det.labels", Shape{*max_det}, DType::kI32);
  out.count = l.graph.tensor("seg.det.count", Shape{1}, DType::kI32);
  const Detections o = out;
  const TensorId lg = *logits, dl = *deltas, props = rpn.boxes, pcount = rpn.count;
  const float side = static_cast<float>(*size);
  l.graph.step_at_build(
      "seg.det.postprocess", {lg, dl, props, pcount}, {scratch, o.boxes, o.scores, o.labels, o.count},
      [=](std::span<const Tensor> v) -> Result<Step> {
        const Tensor &cv = at(v, pcount), &sv = at(v, scratch);
        if (cv.dtype != DType::kI32 || !(cv.shape == Shape{1})) return Error{"seg.det.postprocess: bad proposal count"};
        detect::ScratchCarver carver({sv.as<std::byte>(), sv.bytes()});
        const detect::DetectionScratch s = detect::DetectionScratch::carve(carver, static_cast<int>(rows), cfg.num_classes);
        if (!carver.ok()) return Error{"seg.det.postprocess: scratch smaller than planned"};
        const float* lgp = at(v, lg).as<const float>();
        const float* dlp = at(v, dl).as<const float>();
        const auto* pp = at(v, props).as<const detect::Box>();
        const auto cap = static_cast<size_t>(cfg.max_detections);
        auto* boxes = at(v, o.boxes).as<detect::Box>();
        float* scores = at(v, o.scores).as<float>();
        auto* labels = at(v, o.labels).as<int32_t>();
        auto* count = at(v, o.count).as<int32_t>();
        const auto c = static_cast<size_t>(cfg.num_classes);
        return Step([=](std::span<const Tensor>) {
          const auto n = static_cast<size_t>(live_rows(cv, rows));
          // the scratch holds every class of every row, so the kernel cannot refuse it
          const int d = detect::postprocess_detections({lgp, n * c}, {dlp, n * c * 4}, {pp, n}, cfg, side, side, s,
                                                       {boxes, cap}, {scores, cap}, {labels, cap});
          *count = std::max(d, 0);
          return Status::Ok();
        });
      });
  return out;
}

}  // namespace dfgap::engine::graph
