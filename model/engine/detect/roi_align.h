#pragma once
// RoIAlign over NHWC feature maps with torchvision.ops.roi_align's aligned=False semantics, and
// MultiScaleRoIAlign's assignment of boxes to pyramid levels (poolers.LevelMapper).
#include <span>

#include "model/engine/detect/box.h"

namespace dfgap::engine::detect {

// One feature map (H, W, C) NHWC with its scale relative to the image (1/4 for stride 4).
struct FeatureMap {
  const float* data = nullptr;
  int height = 0, width = 0, channels = 0;
  float scale = 1.0f;
};

// The box (image pixels) pooled to (pooled, pooled, C) NHWC. sampling_ratio > 0: that many
// samples per bin and axis; <= 0: ceil(roi side / pooled) per axis (torchvision's adaptive).
void roi_align(const FeatureMap& map, const Box& box, int pooled, int sampling_ratio,
               float* out);

// LevelMapper (canonical scale 224 at level 4, eps 1e-6): floor(4 + log2(sqrt(area) / 224) +
// eps) clamped to [k_min, k_max], minus k_min: the index into the pooled levels.
int roi_level(const Box& box, int k_min, int k_max);

// MultiScaleRoIAlign.forward for one image: each box pooled from the level roi_level picks,
// levels[0] the finest; k_min / k_max from the levels' scales as torchvision infers them
// (-log2 of the first and last scale). out holds boxes.size() * pooled * pooled * C floats,
// box-major, each (pooled, pooled, C).
void multiscale_roi_align(std::span<const FeatureMap> levels, std::span<const Box> boxes,
                          int pooled, int sampling_ratio, float* out);

}  // namespace dfgap::engine::detect
