#pragma once
// Bilinear x2 upsampling of NHWC, as torch's F.interpolate(scale_factor=2, mode="bilinear",
// align_corners=False): source coordinate (dst + 0.5) / 2 - 0.5 clamped below at 0, the upper
// neighbour clamped to the last row / column (so edges replicate).
#include "common/result.h"
#include "model/engine/tensor.h"

namespace dfgap::engine::ops {

// input [N, H, W, C], output [N, 2H, 2W, C].
Status check_resize_bilinear2x(const Tensor& input, const Tensor& output);
Status resize_bilinear2x_ref(const Tensor& input, const Tensor& output);

}  // namespace dfgap::engine::ops
