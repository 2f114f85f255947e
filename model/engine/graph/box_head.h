#pragma once
// The box branch of SegmentationNet's RoIHeads at eval (torchvision's RoIHeads as seg_net.py
// configures it) on the RPN's proposals: MultiScaleRoIAlign 7 x 7 over P2..P4, TwoMLPHead (fc6,
// fc7, ReLU), FastRCNNPredictor (cls_score, bbox_pred), then postprocess_detections (softmax,
// class-wise decode with weights (10, 10, 5, 5), clip, score threshold, min size, NMS 0.5 per
// class, detections_per_image). Weights "seg.roi_heads.box_head.*", ".box_predictor.*".
#include <optional>
#include <span>

#include <nlohmann/json.hpp>

#include "common/result.h"
#include "model/engine/graph/layers.h"
#include "model/engine/graph/rpn.h"

namespace dfgap::engine::graph {

struct Detections {
  TensorId boxes;   // [detections_per_image, 4] (x1, y1, x2, y2) at the network's size, best first
  TensorId scores;  // [detections_per_image]
  TensorId labels;  // [detections_per_image] int32, 1..classes - 1
  TensorId count;   // [1] int32: how many rows are detections this frame
};

// levels: P2..P4. seg: the config's "seg" object (image_size, score_threshold,
// detections_per_image); score_threshold, when given, replaces the config's (the parity tests
// lower it: the shipped model's detections all score below its 0.05).
Result<Detections> add_box_head(Layers& l, const nlohmann::json& seg, std::span<const TensorId> levels,
                                const RpnOutputs& rpn, std::optional<float> score_threshold = std::nullopt);

}  // namespace dfgap::engine::graph
