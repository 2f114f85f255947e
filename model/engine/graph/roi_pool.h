#pragma once
// seg_net.py's MultiScaleRoIAlign over the pyramid as a graph step: each live box pooled from the
// level torchvision's LevelMapper picks (detect/roi_align.h), NHWC (pooled, pooled, C) per box.
#include <span>
#include <string>

#include "common/result.h"
#include "model/engine/graph/layers.h"

namespace dfgap::engine::graph {

// seg_net.py pools P2..P4 (not P5) with sampling_ratio 2, for the box and the mask head alike.
inline constexpr int kRoiLevels = 3;
inline constexpr int kRoiSamplingRatio = 2;

// levels: P2..P4 ([1, H, W, C] each, the finest first; the scales are inferred from the image
// size as torchvision does: 2^round(log2(H / image_size))). boxes [rows, 4] at the network's
// size, count int32 [1] -> [rows, pooled, pooled, C]; rows past the count are zero.
Result<TensorId> add_roi_pool(Layers& l, const std::string& name, std::span<const TensorId> levels, int image_size,
                              TensorId boxes, TensorId count, int pooled);

}  // namespace dfgap::engine::graph
