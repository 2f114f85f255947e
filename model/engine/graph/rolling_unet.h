#pragma once
// Rolling-UNet, the segmentation backbone (model/train/dfgap/rolling_unet.py), added to a graph
// from its state_dict: DoubleConv and reduce4 with their batch norms folded, the feature
// incentive blocks, the three Lo2 blocks (their BN folded into Lo2.out's conv-half columns), the
// channel norms, max-pooling down and bilinear x2 up with the skip additions.
#include <string>

#include "common/result.h"
#include "model/engine/graph/layers.h"

namespace dfgap::engine::graph {

struct RollingUNetOutputs {
  TensorId global;   // [1, H, W, out_channels] F_global
  TensorId stride4;  // [1, H/4, W/4, w2] the decoder's stride-4 features (d3)
  TensorId stride8;  // [1, H/8, W/8, w3] the decoder's stride-8 features (d4)
};

// x: [1, H, W, in], H and W multiples of 16, already normalised. prefix: the module's name in the
// state_dict ("seg.backbone"); norm_eps: the LayerNorms' epsilon (config seg.norm_eps).
Result<RollingUNetOutputs> add_rolling_unet(Layers& l, const std::string& prefix, float norm_eps, TensorId x);

}  // namespace dfgap::engine::graph
