#pragma once
// int8 reference kernels for the quantized network: per-tensor asymmetric int8 activations
// (real = scale * (q - zero_point)), per-output-channel symmetric int8 weights (Tensor::quant's
// channel_scales along axis 0, zero point 0) and int32 bias in units of input_scale *
// weight_scale[c] (zero point 0) — what XNNPACK's qc8 operators take.
//
// Requantization follows XNNPACK's fp32 scheme, so the two agree to 1 LSB at most:
//   scale_c = input_scale * weight_scale[c] / output_scale   (float, in this order)
//   q = clamp(round_half_even(float(acc) * scale_c), lo - zp, hi - zp) + zp
// with round-half-to-even (the FPU's default mode, XNNPACK's magic-bias / cvtps2dq rounding),
// not TFLite's fixed-point multiplier with round-half-away.
#include <cstdint>

#include "common/result.h"
#include "model/engine/ops/conv2d.h"
#include "model/engine/tensor.h"

namespace dfgap::engine::ops {

// XNNPACK refuses (or, in some builds, aborts on) requantization scales outside this range;
// every int8 operator checks its scales against it at setup and returns an Error instead.
inline constexpr float kMinRequantizationScale = 0x1.0p-32f;
inline constexpr float kMaxRequantizationScale = 256.0f;

// Quantization of input, weights (per channel, axis 0), bias and output; the per-channel
// requantization scales must lie in [kMinRequantizationScale, kMaxRequantizationScale).
Status check_quantization(const Tensor& input, const Tensor& weights, const Tensor& output,
                          const char* what);

int8_t requantize(int32_t acc, float scale, int32_t zero_point, int32_t lo, int32_t hi);

// int8 conv2d (relu clamps at the output zero point, i.e. real 0).
Status conv2d_q8_ref(const Conv2dParams& p, const Tensor& input, const Tensor& weights,
                     const Tensor* bias, const Tensor& output);

// int8 fully connected, weights [out, in] with per-out-channel scales.
Status linear_q8_ref(const Tensor& input, const Tensor& weights, const Tensor* bias,
                     const Tensor& output, bool relu = false);

}  // namespace dfgap::engine::ops
