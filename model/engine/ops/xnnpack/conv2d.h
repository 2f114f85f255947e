#pragma once
// XNNPACK convolutions, same geometry and layouts as ops/conv2d.h (OHWI is XNNPACK's
// [groups, out / groups, kh, kw, in / groups] order, so depthwise runs through groups without
// XNN_FLAG_DEPTHWISE_CONVOLUTION). Weights are packed at creation; the views only need to live
// through the call. input and output must be the arena addresses used every frame.
#include "common/result.h"
#include "model/engine/ops/conv2d.h"
#include "model/engine/ops/xnnpack/operator.h"

namespace dfgap::engine::ops::xnn {

Result<Operator> conv2d_f32(const ThreadPool& pool, const Conv2dParams& p, const Tensor& input,
                            const Tensor& weights, const Tensor* bias, const Tensor& output);

// qc8: int8 activations (per-tensor scale and zero point), per-output-channel int8 weights,
// int32 bias; quantization as in ops/quantized.h, scales validated before XNNPACK sees them.
Result<Operator> conv2d_qc8(const ThreadPool& pool, const Conv2dParams& p, const Tensor& input,
                            const Tensor& weights, const Tensor* bias, const Tensor& output);

}  // namespace dfgap::engine::ops::xnn
