#pragma once
// XNNPACK sigmoid, ReLU (its clamp) and last-dim softmax, as ops/activation.h. GELU and exp have
// no XNNPACK 2022 operator and stay reference kernels.
#include "common/result.h"
#include "model/engine/ops/activation.h"
#include "model/engine/ops/xnnpack/operator.h"

namespace dfgap::engine::ops::xnn {

Result<Operator> sigmoid_f32(const ThreadPool& pool, const Tensor& input, const Tensor& output);
Result<Operator> relu_f32(const ThreadPool& pool, const Tensor& input, const Tensor& output);
Result<Operator> softmax_f32(const ThreadPool& pool, const Tensor& input, const Tensor& output);

}  // namespace dfgap::engine::ops::xnn
