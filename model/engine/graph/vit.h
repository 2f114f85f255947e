#pragma once
// The pose stage's ViT/14 (model/train/dfgap/vit.py) on the live part crops: patch embedding
// (14 x 14 stride 14 conv), CLS token, position embedding, pre-norm blocks
// x + ls1 * attn(LN1 x), x + ls2 * fc2(gelu(fc1(LN2 x))), final LayerNorm (eps 1e-6). The
// position embedding has one row per token of the configured crop size, as the reference's
// (no interpolation); the crops must be that size. LayerScale folds into proj / fc2 at setup.
#include <nlohmann/json.hpp>

#include "common/result.h"
#include "model/engine/graph/live_layers.h"

namespace dfgap::engine::graph {

inline constexpr float kVitNormEps = 1e-6f;

struct VitOutputs {
  // [max_parts, 1 + grid * grid, dim] after the final LayerNorm: token 0 is the CLS feature,
  // tokens 1.. the row-major patch tokens, i.e. each part's (grid, grid, dim) NHWC patch map.
  TensorId tokens;
  int grid = 0;
  int dim = 0;
};

// crops [max_parts, crop_size, crop_size, 3]; pose: the config's "pose" object (crop_size,
// patch, vit_dim, vit_depth, vit_heads). Weights "pose.vit.*".
Result<VitOutputs> add_vit(LiveLayers& l, const nlohmann::json& pose, TensorId crops);

}  // namespace dfgap::engine::graph
