#pragma once
// XNNPACK bilinear x2 with half-pixel centres (no XNN_FLAG_ALIGN_CORNERS, no
// XNN_FLAG_TENSORFLOW_LEGACY_MODE): torch's align_corners=False, edges clamped as there.
#include "common/result.h"
#include "model/engine/ops/resize.h"
#include "model/engine/ops/xnnpack/operator.h"

namespace dfgap::engine::ops::xnn {

Result<Operator> resize_bilinear2x_f32(const ThreadPool& pool, const Tensor& input, const Tensor& output);

}  // namespace dfgap::engine::ops::xnn
