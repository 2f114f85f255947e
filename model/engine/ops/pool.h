#pragma once
// Max and average pooling of NHWC with a square window, no padding, floor output size (torch's
// F.max_pool2d(x, k, s) / F.avg_pool2d(x, k, s) defaults). Rolling-UNet pools 2x2 stride 2.
#include "common/result.h"
#include "model/engine/tensor.h"

namespace dfgap::engine::ops {

struct Pool2dParams {
  int kernel = 2;
  int stride = 2;
};

// input [N, H, W, C], output [N, (H - k) / s + 1, (W - k) / s + 1, C].
Status check_pool2d(const Pool2dParams& p, const Tensor& input, const Tensor& output);
Status max_pool2d_ref(const Pool2dParams& p, const Tensor& input, const Tensor& output);
Status avg_pool2d_ref(const Pool2dParams& p, const Tensor& input, const Tensor& output);

}  // namespace dfgap::engine::ops
