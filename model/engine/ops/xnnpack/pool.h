#pragma once
// XNNPACK max and average pooling, geometry as ops/pool.h (square window, no padding).
#include "common/result.h"
#include "model/engine/ops/pool.h"
#include "model/engine/ops/xnnpack/operator.h"

namespace dfgap::engine::ops::xnn {

Result<Operator> max_pool2d_f32(const ThreadPool& pool, const Pool2dParams& p, const Tensor& input,
                                const Tensor& output);
Result<Operator> avg_pool2d_f32(const ThreadPool& pool, const Pool2dParams& p, const Tensor& input,
                                const Tensor& output);

}  // namespace dfgap::engine::ops::xnn
