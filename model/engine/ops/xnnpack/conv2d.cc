#include "model/engine/ops/xnnpack/conv2d.h"

#include <limits>

#include "model/engine/ops/quantized.h"

namespace dfgap::engine::ops::xnn {

namespace {
struct Geometry {
  uint32_t groups;
  size_t cig, cog, cin, cout;
};
Geometry geometry(const Conv2dParams& p, const Tensor& input, const Tensor& weights) {
  const auto g = static_cast<uint32_t>(p.groups);
  return {g, static_cast<size_t>(weights.shape[3]), static_cast<size_t>(weights.shape[0]) / g,
          static_cast<size_t>(input.shape[3]), static_cast<size_t>(weights.shape[0])};
}
uint32_t u32(int v) { return static_cast<uint32_t>(v); }
}  // namespace

Result<Operator> conv2d_f32(const ThreadPool& pool, const Conv2dParams& p, const Tensor& input,
                            const Tensor& weights, const Tensor* bias, const Tensor& output) {
  if (Status s = check_conv2d(p, input, weights, bias, output, DType::kF32, DType::kF32, DType::kF32); !s)
    return s.error();
  const Geometry g = geometry(p, input, weights);
  xnn_operator_t raw = nullptr;
  const xnn_status cs = xnn_create_convolution2d_nhwc_f32(
      u32(p.pad_top), u32(p.pad_right), u32(p.pad_bottom), u32(p.pad_left), u32(static_cast<int>(weights.shape[1])),
      u32(static_cast<int>(weights.shape[2])), u32(p.stride_h), u32(p.stride_w), u32(p.dilation_h),
      u32(p.dilation_w), g.groups, g.cig, g.cog, g.cin, g.cout, weights.as<const float>(),
      bias ? bias->as<const float>() : nullptr, p.relu ? 0.0f : -std::numeric_limits<float>::infinity(),
      std::numeric_limits<float>::infinity(), 0, &raw);
  Result<Operator::Handle> op = adopt(cs, raw, "xnn_create_convolution2d_nhwc_f32");
  if (!op) return op.error();
  if (Status s = check_status(xnn_setup_convolution2d_nhwc_f32(
                                  op->get(), static_cast<size_t>(input.shape[0]), static_cast<size_t>(input.shape[1]),
                                  static_cast<size_t>(input.shape[2]), input.as<const float>(), output.as<float>(),
                                  pool.get()),
                              "xnn_setup_convolution2d_nhwc_f32");
      !s)
    return s.error();
  return Operator(pool, std::move(*op));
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
      u32(p.pad_top), u32(p.pad_right), u32(p.pad_bottom), u32(p.pad_left), u32(static_cast<int>(weights.shape[1])),
      u32(static_cast<int>(weights.shape[2])), u32(p.stride_h), u32(p.stride_w), u32(p.dilation_h),
      u32(p.dilation_w), g.groups, g.cig, g.cog, g.cin, g.cout, static_cast<int8_t>(input.quant.zero_point),
      input.quant.scale, weights.quant.channel_scales, weights.as<const int8_t>(),
      bias ? bias->as<const int32_t>() : nullptr, static_cast<int8_t>(out_zp), output.quant.scale,
      static_cast<int8_t>(p.relu ? out_zp : -128), int8_t{127}, 0, &raw);
  Result<Operator::Handle> op = adopt(cs, raw, "xnn_create_convolution2d_nhwc_qc8");
  if (!op) return op.error();
  if (Status s = check_status(xnn_setup_convolution2d_nhwc_qc8(
                                  op->get(), static_cast<size_t>(input.shape[0]), static_cast<size_t>(input.shape[1]),
                                  static_cast<size_t>(input.shape[2]), input.as<const int8_t>(), output.as<int8_t>(),
                                  pool.get()),
                              "xnn_setup_convolution2d_nhwc_qc8");
      !s)
    return s.error();
  return Operator(pool, std::move(*op));
}

}  // namespace dfgap::engine::ops::xnn
