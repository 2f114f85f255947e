#pragma once
// int8 <-> float32 at the boundaries of the int8 network: LayerNorm, GELU, softmax and the
// attention products have no int8 kernel here, so the graph dequantizes before them and
// quantizes after. Quantization is the activation's per-tensor Tensor::quant; rounding is
// half-to-even (XNNPACK's convert), q = clamp(round(x / scale) + zero_point, -128, 127).
#include "common/result.h"
#include "model/engine/tensor.h"

namespace dfgap::engine::ops {

// input f32 / output i8 (quantize) or input i8 / output f32 (dequantize), same shape.
Status check_convert(const Tensor& input, const Tensor& output, DType from, DType to);
Status quantize_ref(const Tensor& input, const Tensor& output);
Status dequantize_ref(const Tensor& input, const Tensor& output);

}  // namespace dfgap::engine::ops
