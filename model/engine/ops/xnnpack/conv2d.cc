#include "model/engine/ops/xnnpack/conv2d.h"

#include <limits>

#include "model/engine/ops/quantized.h"

namespace dfgap::engine::ops::xnn {

namespace {
// XNNPACK's convolution geometry arguments, in its order, from our params and views.
struct Geometry {
  uint32_t pad_top, pad_right, pad_bottom, pad_left, kh, kw, sh, sw, dh, dw, groups;
  size_t cig, cog, cin, cout, n, h, w;
};
Geometry geometry(const Conv2dParams& p, const Tensor& input, const Tensor& weights) {
  auto u = [](int64_t v) { return static_cast<uint32_t>(v); };
  auto z = [](int64_t v) { return static_cast<size_t>(v); };
  return {u(p.pad_top), u(p.pad_right), u(p.pad_bottom), u(p.pad_left), u(weights.shape[1]), u(weights.shape[2]),
          u(p.stride_h), u(p.stride_w), u(p.dilation_h), u(p.dilation_w), u(p.groups), z(weights.shape[3]),
          z(weights.shape[0] / p.groups), z(input.shape[3]), z(weights.shape[0]), z(input.shape[0]),
          z(input.shape[1]), z(input.shape[2])};
}
}  // namespace

Result<Operator> conv2d_f32(const ThreadPool& pool, const Conv2dParams& p, const Tensor& input,
                            const Tensor& weights, const Tensor* bias, const Tensor& output) {
  if (Status s = check_conv2d(p, input, weights, bias, output, DType::kF32, DType::kF32, DType::kF32); !s)
    return s.error();
  const Geometry g = geometry(p, input, weights);
  xnn_operator_t raw = nullptr;
  const xnn_status cs = xnn_create_convolution2d_nhwc_f32(
      g.pad_top, g.pad_right, g.pad_bottom, g.pad_left, g.kh, g.kw, g.sh, g.sw, g.dh, g.dw, g.groups, g.cig,
      g.cog, g.cin, g.cout, weights.as<const float>(), bias ? bias->as<const float>() : nullptr,
      p.relu ? 0.0f : -std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(), 0, &raw);
  return set_up_operator(pool, cs, raw, "xnn_create_convolution2d_nhwc_f32", "xnn_setup_convolution2d_nhwc_f32",
                         [&](xnn_operator_t op) {
                           return xnn_setup_convolution2d_nhwc_f32(op, g.n, g.h, g.w, input.as<const float>(),
                                                                   output.as<float>(), pool.get());
                         });
}

Result<Operator> conv2d_qc8(const ThreadPool& pool, const Conv2dParams& p, const Tensor& input,
                            const Tensor& weights, const Tensor* bias, const Tensor& output) {
  if (Status s = check_conv2d(p, input, weights, bias, output, DType::kI8, DType::kI8, DType::kI32); !s)
    return s.error();
  if (Status s = check_quantization(input, weights, output, "conv2d_qc8"); !s) return s.error();
  const Geometry g = geometry(p, input, weights);
  const int32_t out_zp = output.quant.zero_point;
  xnn_operator_t raw = nullptr;
  const xnn_status cs = xnn_create_convolution2d_nhwc_qc8(
      g.pad_top, g.pad_right, g.pad_bottom, g.pad_left, g.kh, g.kw, g.sh, g.sw, g.dh, g.dw, g.groups, g.cig,
      g.cog, g.cin, g.cout, static_cast<int8_t>(input.quant.zero_point), input.quant.scale,
      weights.quant.channel_scales, weights.as<const int8_t>(), bias ? bias->as<const int32_t>() : nullptr,
      static_cast<int8_t>(out_zp), output.quant.scale, static_cast<int8_t>(p.relu ? out_zp : -128), int8_t{127}, 0,
      &raw);
  return set_up_operator(pool, cs, raw, "xnn_create_convolution2d_nhwc_qc8", "xnn_setup_convolution2d_nhwc_qc8",
                         [&](xnn_operator_t op) {
                           return xnn_setup_convolution2d_nhwc_qc8(op, g.n, g.h, g.w, input.as<const int8_t>(),
                                                                   output.as<int8_t>(), pool.get());
                         });
}

}  // namespace dfgap::engine::ops::xnn
