#pragma once
// The RPN of SegmentationNet at eval (torchvision's RegionProposalNetwork as seg_net.py
// configures it) added to a graph: the shared RPNHead (3x3 conv + ReLU, 1x1 objectness and box
// deltas) on P2..P5, whose NHWC outputs line up with the anchors laid out once at setup, then
// detect/proposals.h's filter_proposals with its scratch in the arena.
#include <span>

#include <nlohmann/json.hpp>

#include "common/result.h"
#include "model/engine/graph/layers.h"

namespace dfgap::engine::graph {

struct RpnOutputs {
  TensorId boxes;   // [post_nms_top_n, 4] (x1, y1, x2, y2) at the network's size, best first
  TensorId scores;  // [post_nms_top_n] objectness probabilities
  TensorId count;   // [1] int32: how many rows of boxes / scores are proposals this frame
};

// levels: P2..P5 in order. seg: the config's "seg" object (image_size, anchor_sizes given for a
// 256 px input, optional anchor_ratios (height / width), rpn_pre_nms_test, rpn_post_nms_test).
// Weights "seg.rpn.head.*".
Result<RpnOutputs> add_rpn(Layers& l, const nlohmann::json& seg, std::span<const TensorId> levels);

}  // namespace dfgap::engine::graph
