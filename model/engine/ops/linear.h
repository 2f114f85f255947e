#pragma once
// Fully connected layer over the last dimension, with PyTorch's nn.Linear weight layout
// [out, in] kept as is (it is also XNNPACK's default, and the OHWI layout of the equivalent 1x1
// convolution), so the loader copies Linear weights without a transpose.
#include "common/result.h"
#include "model/engine/tensor.h"

namespace dfgap::engine::ops {

// input [..., in], weights [out, in], bias [out] or null, output [..., out] (same leading dims).
Status check_linear(const Tensor& input, const Tensor& weights, const Tensor* bias,
                    const Tensor& output, DType activation, DType weight, DType bias_type);

// float32 reference: y = x W^T + b (ReLU when relu), accumulated in float in input order.
Status linear_ref(const Tensor& input, const Tensor& weights, const Tensor* bias,
                  const Tensor& output, bool relu = false);

}  // namespace dfgap::engine::ops
