#pragma once
// The mixture probability model (model/train/dfgap/mixture.py, paper eqs 1-4) added to a graph:
// the coordinate encoding appended to the pooled F_global, the encode conv, the K components from
// the spatially pooled features, the per-pixel mixture weights and background, the density map
// P and the fuse conv to F_prob. The map and the components are detect/mixture_map.h's.
#include <string>

#include "common/result.h"
#include "model/engine/graph/layers.h"

namespace dfgap::engine::graph {

struct MixtureOutputs {
  TensorId features;   // [1, h, w, prob_channels] F_prob
  TensorId mu;         // [K, 2] centres (x, y)
  TensorId sigma;      // [K, 2]
  TensorId rho;        // [K]
  TensorId pi_logits;  // [1, h, w, K] (softmax over K gives the mixture weights pi)
  TensorId map;        // [1, h, w, K + 1] P = [pi_k p_k]_k ++ P_bg
};

inline constexpr float kMixtureRhoMax = 0.95f;  // MixtureProbabilityModel's default, which the model keeps

// x: [1, h, w, C], h == w (the pooled mean is one square window). m: the module ("seg.mpm").
Result<MixtureOutputs> add_mixture(Layers& l, const std::string& m, TensorId x);

}  // namespace dfgap::engine::graph
