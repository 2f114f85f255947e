#pragma once
// XNNPACK fully connected layers over the last dim, weights [out, in] as ops/linear.h.
#include "common/result.h"
#include "model/engine/ops/linear.h"
#include "model/engine/ops/xnnpack/operator.h"

namespace dfgap::engine::ops::xnn {

Result<Operator> linear_f32(const ThreadPool& pool, const Tensor& input, const Tensor& weights,
                            const Tensor* bias, const Tensor& output, bool relu = false);

// Per-channel int8: XNNPACK 2022 has no qc8 fully connected (its qs8 one takes one weight
// scale), so this is the qc8 1x1 convolution over a [1, rows, 1, in] view of the input.
Result<Operator> linear_qc8(const ThreadPool& pool, const Tensor& input, const Tensor& weights,
                            const Tensor* bias, const Tensor& output, bool relu = false);

}  // namespace dfgap::engine::ops::xnn
