#include "model/engine/detect/proposals.h"

#include <algorithm>
#include <cmath>

#include "model/engine/detect/box_coder.h"

namespace dfgap::engine::detect {

namespace {

float sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }

// The first `cap` survivors of batched NMS over the first n candidates, copied out by
// descending score; out_groups may be empty.
int nms_and_gather(const Candidates& cand, size_t n, double iou_threshold, size_t cap,
                   std::span<Box> out_boxes, std::span<float> out_scores,
                   std::span<int32_t> out_groups) {
  const int kept = batched_nms(cand.boxes.first(n), cand.scores.first(n), cand.groups.first(n),
                               iou_threshold, cand.nms, cand.keep.first(std::min(cap, n)));
  for (int i = 0; i < kept; ++i) {
    const auto j = static_cast<size_t>(cand.keep[static_cast<size_t>(i)]);
    out_boxes[static_cast<size_t>(i)] = cand.boxes[j];
    out_scores[static_cast<size_t>(i)] = cand.scores[j];
    if (!out_groups.empty()) out_groups[static_cast<size_t>(i)] = cand.groups[j];
  }
  return kept;
}

}  // namespace

Candidates Candidates::carve(ScratchCarver& c, size_t n) {
  Candidates s;
  s.boxes = c.take<Box>(n);
  s.scores = c.take<float>(n);
  s.groups = c.take<int32_t>(n);
  s.keep = c.take<int32_t>(n);
  s.nms.order = c.take<int32_t>(n);
  s.nms.suppressed = c.take<uint8_t>(n);
  s.nms.shifted = c.take<Box>(n);
  return s;
}

RpnScratch RpnScratch::carve(ScratchCarver& c, int max_level_anchors, int max_candidates) {
  RpnScratch s;
  s.index = c.take<int32_t>(static_cast<size_t>(std::max(max_level_anchors, 0)));
  s.candidates = Candidates::carve(c, static_cast<size_t>(std::max(max_candidates, 0)));
  return s;
}

// filter_proposals' order: top-n logits per level, decode, sigmoid, clip, drop small and
// low-scoring boxes, NMS per level, keep the first post_nms_top_n.
int rpn_proposals(std::span<const RpnLevel> levels, const RpnConfig& cfg, float image_h,
                  float image_w, const RpnScratch& s, std::span<Box> out_boxes,
                  std::span<float> out_scores) {
  const Candidates& cand = s.candidates;
  size_t n = 0;
  for (size_t l = 0; l < levels.size(); ++l) {
    const RpnLevel& lv = levels[l];
    const size_t count = lv.anchors.size();
    if (lv.logits.size() < count || lv.deltas.size() < 4 * count || s.index.size() < count)
      return -1;
    const int k = top_k(lv.logits.first(count), cfg.pre_nms_top_n, s.index);
    if (n + static_cast<size_t>(k) > cand.boxes.size()) return -1;
    for (int t = 0; t < k; ++t) {
      const auto a = static_cast<size_t>(s.index[static_cast<size_t>(t)]);
      const Box b = clip_box(decode_box(lv.anchors[a], &lv.deltas[4 * a], kRpnBoxWeights),
                             image_h, image_w);
      const float score = sigmoid(lv.logits[a]);
      if (!box_big_enough(b, cfg.min_size) || !(score >= cfg.score_threshold)) continue;
      cand.boxes[n] = b;
      cand.scores[n] = score;
      cand.groups[n] = static_cast<int32_t>(l);
      ++n;
    }
  }
  const size_t cap = std::min({static_cast<size_t>(std::max(cfg.post_nms_top_n, 0)),
                               out_boxes.size(), out_scores.size()});
  return nms_and_gather(cand, n, cfg.nms_threshold, cap, out_boxes, out_scores, {});
}

DetectionScratch DetectionScratch::carve(ScratchCarver& c, int max_proposals, int num_classes) {
  DetectionScratch s;
  s.probs = c.take<float>(static_cast<size_t>(std::max(num_classes, 0)));
  s.candidates = Candidates::carve(c, static_cast<size_t>(std::max(max_proposals, 0)) *
                                          static_cast<size_t>(std::max(num_classes - 1, 0)));
  return s;
}

// postprocess_detections' order: decode every class's box, softmax, clip, drop background,
// keep scores > threshold and boxes of sides >= min_size, NMS per class, the first
// max_detections. Candidates are proposal-major, class-minor, as its reshape(-1) makes them.
int postprocess_detections(std::span<const float> class_logits,
                           std::span<const float> box_regression, std::span<const Box> proposals,
                           const DetectionConfig& cfg, float image_h, float image_w,
                           const DetectionScratch& s, std::span<Box> out_boxes,
                           std::span<float> out_scores, std::span<int32_t> out_labels) {
  const auto c = static_cast<size_t>(cfg.num_classes);
  const size_t np = proposals.size();
  if (c < 2 || class_logits.size() < np * c || box_regression.size() < np * c * 4 ||
      s.probs.size() < c || s.candidates.boxes.size() < np * (c - 1))
    return -1;
  const Candidates& cand = s.candidates;
  size_t n = 0;
  for (size_t p = 0; p < np; ++p) {
    const float* logits = &class_logits[p * c];
    const float top = *std::max_element(logits, logits + c);
    float sum = 0.0f;
    for (size_t k = 0; k < c; ++k) sum += (s.probs[k] = std::exp(logits[k] - top));
    const float inv = 1.0f / sum;
    for (size_t k = 1; k < c; ++k) {
      const float score = s.probs[k] * inv;
      if (!(score > cfg.score_threshold)) continue;
      const Box b = clip_box(decode_box(proposals[p], &box_regression[(p * c + k) * 4],
                                        kHeadBoxWeights),
                             image_h, image_w);
      if (!box_big_enough(b, cfg.min_size)) continue;
      cand.boxes[n] = b;
      cand.scores[n] = score;
      cand.groups[n] = static_cast<int32_t>(k);
      ++n;
    }
  }
  const size_t cap = std::min({static_cast<size_t>(std::max(cfg.max_detections, 0)),
                               out_boxes.size(), out_scores.size(), out_labels.size()});
  return nms_and_gather(cand, n, cfg.nms_threshold, cap, out_boxes, out_scores, out_labels);
}

}  // namespace dfgap::engine::detect
