#pragma once
// XNNPACK add, multiply (same shape or a per-channel vector, as ops/elementwise.h) and the
// channel concatenation as two strided copies into the halves of each output pixel.
#include "common/result.h"
#include "model/engine/ops/elementwise.h"
#include "model/engine/ops/xnnpack/operator.h"

namespace dfgap::engine::ops::xnn {

Result<Operator> add_f32(const ThreadPool& pool, const Tensor& a, const Tensor& b, const Tensor& output);
Result<Operator> multiply_f32(const ThreadPool& pool, const Tensor& a, const Tensor& b,
                              const Tensor& output);
Result<Operator> concat_channels_f32(const ThreadPool& pool, const Tensor& a, const Tensor& b,
                                     const Tensor& output);

}  // namespace dfgap::engine::ops::xnn
