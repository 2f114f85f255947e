#pragma once
// The mask branch of SegmentationNet's RoIHeads at eval on the box head's detections:
// MultiScaleRoIAlign 14 x 14 over P2..P4, MaskRCNNHeads (3 x 3 conv + ReLU per layer),
// MaskRCNNPredictor (ConvTranspose2d conv5_mask + ReLU, 1 x 1 mask_fcn_logits), then
// maskrcnn_inference: the sigmoid of each detection's label channel.
// Weights "seg.roi_heads.mask_head.*", ".mask_predictor.*".
#include <span>
#include <string_view>

#include <nlohmann/json.hpp>

#include "common/result.h"
#include "model/engine/graph/box_head.h"

namespace dfgap::engine::graph {

// The RoI heads' modules whose rank-4 weights are Conv2d's (for conv_weight_names, beside
// kSegmentationConvModules): the mask predictor's conv5_mask is a ConvTranspose2d (IOHW), and
// stays out.
inline constexpr std::string_view kDetectionConvModules[] = {"seg.roi_heads.mask_head.",
                                                              "seg.roi_heads.mask_predictor.mask_fcn_logits"};

// levels: P2..P4; seg: the config's "seg" object (image_size). -> [detections_per_image, 28, 28]
// mask probabilities of each detection's label, rows past det.count zero.
Result<TensorId> add_mask_head(Layers& l, const nlohmann::json& seg, std::span<const TensorId> levels,
                               const Detections& det);

}  // namespace dfgap::engine::graph
