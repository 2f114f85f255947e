#pragma once
// SegmentationNet.features (model/train/dfgap/seg_net.py): the fixed ImageNet normalisation, the
// Rolling-UNet backbone, F_global average-pooled 4 x 4 (the map the mixture model and the fusion
// conv read; the full-resolution F_global feeds nothing else), the mixture model, the fusion conv
// and the pyramid P2..P5 the RPN and the RoI heads read.
#include <string_view>

#include <nlohmann/json.hpp>

#include "common/result.h"
#include "model/engine/graph/mixture.h"
#include "model/engine/graph/rolling_unet.h"

namespace dfgap::engine::graph {

struct SegmentationFeatures {
  TensorId image;         // [1, S, S, 3] RGB in [0, 1], written by the caller before run()
  TensorId global;        // [1, S, S, G]
  TensorId global_pool4;  // [1, S/4, S/4, G]
  TensorId stride4;       // [1, S/4, S/4, w2]
  TensorId stride8;       // [1, S/8, S/8, w3]
  bool has_mixture = false;  // config seg.mpm
  MixtureOutputs mixture;    // when has_mixture
  TensorId fused;         // [1, S/4, S/4, fused_channels]
  TensorId p2, p3, p4, p5;  // [1, S/4 .. S/32, S/4 .. S/32, fpn_channels]
};

// The modules of SegmentationNet whose rank-4 weights are Conv2d's (for conv_weight_names).
inline constexpr std::string_view kSegmentationConvModules[] = {"seg.backbone.", "seg.mpm.", "seg.fuse.",
                                                                 "seg.lateral2.", "seg.lateral3.", "seg.down4.",
                                                                 "seg.rpn.head."};

// seg: the model file's config "seg" object (image_size, norm_eps, mpm). Weights under "seg.".
Result<SegmentationFeatures> add_segmentation_features(Layers& l, const nlohmann::json& seg);

}  // namespace dfgap::engine::graph
