#pragma once
// XNNPACK's f32 <-> qs8 converts, as ops/convert.h.
#include "common/result.h"
#include "model/engine/ops/convert.h"
#include "model/engine/ops/xnnpack/operator.h"

namespace dfgap::engine::ops::xnn {

Result<Operator> quantize_f32(const ThreadPool& pool, const Tensor& input, const Tensor& output);
Result<Operator> dequantize_f32(const ThreadPool& pool, const Tensor& input, const Tensor& output);

}  // namespace dfgap::engine::ops::xnn
