#pragma once
// Elementwise sum and product (the UNet's skip additions, the residuals, LayerScale's per-channel
// gain where it is not folded into the preceding linear) and concatenation along the last
// (channel) dim (Lo2's two branches, its MLP and conv halves), float32.
#include "common/result.h"
#include "model/engine/tensor.h"

namespace dfgap::engine::ops {

// b has a's shape, or is a vector [C] over a's last dim (broadcast); output has a's shape.
Status check_binary(const Tensor& a, const Tensor& b, const Tensor& output, const char* what);
Status add_ref(const Tensor& a, const Tensor& b, const Tensor& output);
Status multiply_ref(const Tensor& a, const Tensor& b, const Tensor& output);

// a [..., Ca], b [..., Cb] with equal leading dims -> output [..., Ca + Cb].
Status check_concat(const Tensor& a, const Tensor& b, const Tensor& output);
Status concat_channels_ref(const Tensor& a, const Tensor& b, const Tensor& output);

}  // namespace dfgap::engine::ops
