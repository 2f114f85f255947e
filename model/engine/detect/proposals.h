#pragma once
// The RPN's proposal selection (torchvision RegionProposalNetwork.filter_proposals at eval) and
// the box head's detection post-processing (RoIHeads.postprocess_detections), composed from
// the box coder and NMS kernels, one image at a time.
#include <cstdint>
#include <span>

#include "model/engine/detect/box.h"
#include "model/engine/detect/nms.h"
#include "model/engine/detect/scratch.h"

namespace dfgap::engine::detect {

// One pyramid level of the RPN head's output in NHWC order, (H, W, A) logits and (H, W, A * 4)
// deltas, with the level's anchors in the same order (grid_anchors).
struct RpnLevel {
  std::span<const float> logits;
  std::span<const float> deltas;
  std::span<const Box> anchors;
};

// seg_net.py's RegionProposalNetwork at eval: torchvision's min_size 1e-3 and score_thresh 0.
struct RpnConfig {
  int pre_nms_top_n = 500;  // per level
  int post_nms_top_n = 200;
  double nms_threshold = 0.7;
  float min_size = 1e-3f;
  float score_threshold = 0.0f;
};

// Boxes that passed the filters, with their scores and groups (levels or classes), before NMS.
struct Candidates {
  std::span<Box> boxes;
  std::span<float> scores;
  std::span<int32_t> groups;
  std::span<int32_t> keep;
  NmsScratch nms;

  static Candidates carve(ScratchCarver& c, size_t n);
};

struct RpnScratch {
  std::span<int32_t> index;  // the largest level's anchor count
  Candidates candidates;     // sum over levels of min(pre_nms_top_n, anchors)

  static RpnScratch carve(ScratchCarver& c, int max_level_anchors, int max_candidates);
};

// Proposals by descending objectness probability; returns the count (at most post_nms_top_n
// and the outputs' size), or -1 when the scratch is too small for the levels given.
int rpn_proposals(std::span<const RpnLevel> levels, const RpnConfig& cfg, float image_h,
                  float image_w, const RpnScratch& scratch, std::span<Box> out_boxes,
                  std::span<float> out_scores);

// seg_net.py's RoIHeads at eval: box coder weights (10, 10, 5, 5), torchvision's min_size 1e-2.
struct DetectionConfig {
  int num_classes = 10;  // background included
  float score_threshold = 0.05f;
  double nms_threshold = 0.5;
  int max_detections = 48;
  float min_size = 1e-2f;
};

struct DetectionScratch {
  std::span<float> probs;  // num_classes
  Candidates candidates;   // max proposals * (num_classes - 1)

  static DetectionScratch carve(ScratchCarver& c, int max_proposals, int num_classes);
};

// class_logits (N, num_classes) and box_regression (N, num_classes * 4) of the box predictor
// for proposals (N) -> detections by descending score with labels 1..num_classes - 1. Returns
// the count, or -1 when the scratch is too small.
int postprocess_detections(std::span<const float> class_logits,
                           std::span<const float> box_regression, std::span<const Box> proposals,
                           const DetectionConfig& cfg, float image_h, float image_w,
                           const DetectionScratch& scratch, std::span<Box> out_boxes,
                           std::span<float> out_scores, std::span<int32_t> out_labels);

}  // namespace dfgap::engine::detect
