#pragma once
// 2-D convolution over NHWC activations with OHWI weights (out, kh, kw, in / groups), the
// engine's layout rule. groups == in channels == out channels is the depthwise case; a 1x1 conv
// is the per-pixel fully connected layer. Padding is explicit per side, as PyTorch's symmetric
// `padding=` and any asymmetric export both map onto it.
#include "common/result.h"
#include "model/engine/tensor.h"

namespace dfgap::engine::ops {

struct Conv2dParams {
  int stride_h = 1, stride_w = 1;
  int pad_top = 0, pad_bottom = 0, pad_left = 0, pad_right = 0;
  int dilation_h = 1, dilation_w = 1;
  int groups = 1;
  bool relu = false;  // fused ReLU on the output (BN is folded into weights before it)
};

// Checks every view against the geometry (input [N,H,W,Cin], weights [Cout,KH,KW,Cin/groups],
// bias [Cout] or null, output [N,OH,OW,Cout]) with the given activation / weight / bias dtypes.
Status check_conv2d(const Conv2dParams& p, const Tensor& input, const Tensor& weights,
                    const Tensor* bias, const Tensor& output, DType activation, DType weight,
                    DType bias_type);

// The output shape PyTorch's Conv2d gives for this input and weight shape (floor division).
Result<Shape> conv2d_output_shape(const Conv2dParams& p, const Shape& input, const Shape& weights);

// float32 reference: out = act(sum in * w + bias), accumulated in float in (ky, kx, ic) order.
Status conv2d_ref(const Conv2dParams& p, const Tensor& input, const Tensor& weights,
                  const Tensor* bias, const Tensor& output);

}  // namespace dfgap::engine::ops
