#include "model/engine/ops/conv2d.h"

#include <algorithm>
#include <string>

#include "model/engine/ops/check.h"
#include "model/engine/ops/conv2d_loop.h"

namespace dfgap::engine::ops {

Result<Shape> conv2d_output_shape(const Conv2dParams& p, const Shape& in, const Shape& w) {
  if (p.stride_h < 1 || p.stride_w < 1 || p.dilation_h < 1 || p.dilation_w < 1 || p.groups < 1 ||
      p.pad_top < 0 || p.pad_bottom < 0 || p.pad_left < 0 || p.pad_right < 0)
    return Error{"conv2d: stride, dilation and groups must be >= 1 and padding >= 0"};
  if (in.rank != 4 || w.rank != 4) return Error{"conv2d: input and weights must be rank 4"};
  const int64_t span_h = p.dilation_h * (w[1] - 1) + 1, span_w = p.dilation_w * (w[2] - 1) + 1;
  const int64_t padded_h = in[1] + p.pad_top + p.pad_bottom, padded_w = in[2] + p.pad_left + p.pad_right;
  if (padded_h < span_h || padded_w < span_w)
    return Error{"conv2d: kernel " + shape_string(w) + " larger than padded input " + shape_string(in)};
  return Shape{in[0], (padded_h - span_h) / p.stride_h + 1, (padded_w - span_w) / p.stride_w + 1, w[0]};
}

Status check_conv2d(const Conv2dParams& p, const Tensor& input, const Tensor& weights,
                    const Tensor* bias, const Tensor& output, DType activation, DType weight,
                    DType bias_type) {
  if (Status s = check_tensor(input, activation, 4, "conv2d input"); !s) return s;
  if (Status s = check_tensor(weights, weight, 4, "conv2d weights"); !s) return s;
  if (Status s = check_tensor(output, activation, 4, "conv2d output"); !s) return s;
  const int64_t cin = input.shape[3], cout = weights.shape[0];
  if (cin % p.groups || cout % p.groups)
    return Error{"conv2d: " + std::to_string(p.groups) + " groups do not divide in channels " +
                 std::to_string(cin) + " and out channels " + std::to_string(cout)};
  if (weights.shape[3] != cin / p.groups)
    return Error{"conv2d weights " + shape_string(weights.shape) + ": want " +
                 std::to_string(cin / p.groups) + " input channels per group (OHWI)"};
  if (bias) {
    if (Status s = check_tensor(*bias, bias_type, 1, "conv2d bias"); !s) return s;
    if (Status s = check_shape(*bias, Shape{cout}, "conv2d bias"); !s) return s;
  }
  Result<Shape> want = conv2d_output_shape(p, input.shape, weights.shape);
  if (!want) return want.error();
  return check_shape(output, *want, "conv2d output");
}

Status conv2d_ref(const Conv2dParams& p, const Tensor& input, const Tensor& weights,
                  const Tensor* bias, const Tensor& output) {
  if (Status s = check_conv2d(p, input, weights, bias, output, DType::kF32, DType::kF32, DType::kF32); !s)
    return s;
  const float* x = input.as<const float>();
  const float* w = weights.as<const float>();
  const float* b = bias ? bias->as<const float>() : nullptr;
  float* y = output.as<float>();
  for_each_conv2d_output(p, input.shape, weights.shape, output.shape,
                         [&](int64_t out_index, int64_t oc, const auto& taps) {
                           float acc = b ? b[oc] : 0.0f;
                           taps([&](int64_t x_index, int64_t w_index) { acc += x[x_index] * w[w_index]; });
                           y[out_index] = p.relu ? std::max(acc, 0.0f) : acc;
                         });
  return Status::Ok();
}

}  // namespace dfgap::engine::ops
