#include "model/engine/ops/quantized.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "model/engine/ops/check.h"
#include "model/engine/ops/conv2d_loop.h"
#include "model/engine/ops/linear.h"

namespace dfgap::engine::ops {

Status check_quantization(const Tensor& input, const Tensor& weights, const Tensor& output,
                          const char* what) {
  const std::string w = what;
  for (const Tensor* t : {&input, &output}) {
    if (!(t->quant.scale > 0.0f) || !std::isfinite(t->quant.scale))
      return Error{w + ": activation scale " + std::to_string(t->quant.scale) + " is not positive"};
    if (t->quant.zero_point < -128 || t->quant.zero_point > 127)
      return Error{w + ": zero point " + std::to_string(t->quant.zero_point) + " outside int8"};
  }
  if (weights.quant.channel_scales == nullptr || weights.quant.axis != 0)
    return Error{w + ": weights need per-output-channel scales along axis 0"};
  for (int64_t c = 0; c < weights.shape[0]; ++c) {
    const float ws = weights.quant.channel_scales[c];
    const float scale = input.quant.scale * ws / output.quant.scale;
    if (!(ws > 0.0f) || !(scale >= kMinRequantizationScale) || !(scale < kMaxRequantizationScale))
      return Error{w + ": output channel " + std::to_string(c) + " has weight scale " +
                   std::to_string(ws) + " and requantization scale " + std::to_string(scale) +
                   ", outside [2^-32, 256)"};
  }
  return Status::Ok();
}

int8_t requantize(int32_t acc, float scale, int32_t zero_point, int32_t lo, int32_t hi) {
  float v = static_cast<float>(acc) * scale;
  v = std::min(std::max(v, static_cast<float>(lo - zero_point)), static_cast<float>(hi - zero_point));
  return static_cast<int8_t>(std::nearbyint(v) + static_cast<float>(zero_point));
}

Status conv2d_q8_ref(const Conv2dParams& p, const Tensor& input, const Tensor& weights,
                     const Tensor* bias, const Tensor& output) {
  if (Status s = check_conv2d(p, input, weights, bias, output, DType::kI8, DType::kI8, DType::kI32); !s)
    return s;
  if (Status s = check_quantization(input, weights, output, "conv2d_q8"); !s) return s;
  const int8_t* x = input.as<const int8_t>();
  const int8_t* w = weights.as<const int8_t>();
  const int32_t* b = bias ? bias->as<const int32_t>() : nullptr;
  int8_t* y = output.as<int8_t>();
  const int32_t in_zp = input.quant.zero_point, out_zp = output.quant.zero_point;
  const int32_t lo = p.relu ? out_zp : -128;
  for_each_conv2d_output(p, input.shape, weights.shape, output.shape,
                         [&](int64_t out_index, int64_t oc, const auto& taps) {
                           int32_t acc = b ? b[oc] : 0;
                           taps([&](int64_t xi, int64_t wi) { acc += (int32_t{x[xi]} - in_zp) * int32_t{w[wi]}; });
                           const float scale = input.quant.scale * weights.quant.channel_scales[oc] / output.quant.scale;
                           y[out_index] = requantize(acc, scale, out_zp, lo, 127);
                         });
  return Status::Ok();
}

Status linear_q8_ref(const Tensor& input, const Tensor& weights, const Tensor* bias,
                     const Tensor& output, bool relu) {
  if (Status s = check_linear(input, weights, bias, output, DType::kI8, DType::kI8, DType::kI32); !s)
    return s;
  if (Status s = check_quantization(input, weights, output, "linear_q8"); !s) return s;
  const int64_t in = weights.shape[1], out = weights.shape[0], rows = input.shape.elements() / in;
  const int8_t* x = input.as<const int8_t>();
  const int8_t* w = weights.as<const int8_t>();
  const int32_t* b = bias ? bias->as<const int32_t>() : nullptr;
  int8_t* y = output.as<int8_t>();
  const int32_t in_zp = input.quant.zero_point, out_zp = output.quant.zero_point;
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t o = 0; o < out; ++o) {
      int32_t acc = b ? b[o] : 0;
      for (int64_t i = 0; i < in; ++i) acc += (int32_t{x[r * in + i]} - in_zp) * int32_t{w[o * in + i]};
      const float scale = input.quant.scale * weights.quant.channel_scales[o] / output.quant.scale;
      y[r * out + o] = requantize(acc, scale, out_zp, relu ? out_zp : -128, 127);
    }
  return Status::Ok();
}

}  // namespace dfgap::engine::ops
