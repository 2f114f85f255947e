#pragma once
// Elementwise activations and the last-dim softmax, float32. input and output have the same
// shape; they may be the same view (in place).
#include "common/result.h"
#include "model/engine/tensor.h"

namespace dfgap::engine::ops {

// Exact GELU, x * 0.5 * (1 + erf(x / sqrt(2))): torch's default (approximate="none").
Status gelu_ref(const Tensor& input, const Tensor& output);
// The same through Eigen's vectorized erf (a rational fit good to a few ulp): std::erf per
// element was most of the Rolling-UNet's GELU time. Checked against gelu_ref.
Status gelu(const Tensor& input, const Tensor& output);
Status sigmoid_ref(const Tensor& input, const Tensor& output);
Status exp_ref(const Tensor& input, const Tensor& output);
Status relu_ref(const Tensor& input, const Tensor& output);

// Softmax over the last dim, max-subtracted so large logits do not overflow.
Status softmax_ref(const Tensor& input, const Tensor& output);

// The softmax of one row, shared with the attention kernel.
void softmax_row(const float* x, int64_t n, float* y);

}  // namespace dfgap::engine::ops
