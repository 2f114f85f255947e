#include "model/engine/graph/live_parts.h"

#include <algorithm>
#include <limits>

#include "model/engine/ops/convert.h"
#include "model/engine/ops/linear.h"
#include "model/engine/ops/quantized.h"

namespace dfgap::engine::graph {

int live_parts(const Tensor& count, int64_t max_parts) {
  const int32_t n = *count.as<const int32_t>();
  return static_cast<int>(std::clamp<int64_t>(n, 0, max_parts));
}

Tensor leading(const Tensor& t, int64_t n) {
  Tensor v = t;
  v.shape[0] = n;
  return v;
}

Status LiveOperator::run(int parts) {
  if (parts <= 0) return Status::Ok();
  if (parts != parts_) {
    if (Status s = ops::xnn::check_status(setup_(op_.get(), static_cast<size_t>(parts)), "xnn_setup (live parts)"); !s)
      return s;
    parts_ = parts;
  }
  return ops::xnn::check_status(xnn_run_operator(op_.get(), pool_->get()), "xnn_run_operator");
}

static Result<LiveOperator> adopt_live(const ops::xnn::ThreadPool& pool, xnn_status created, xnn_operator_t raw,
                                       const char* create_name, LiveOperator::Setup setup, int parts) {
  Result<ops::xnn::Operator::Handle> op = ops::xnn::adopt(created, raw, create_name);
  if (!op) return op.error();
  if (Status s = ops::xnn::check_status(setup(op->get(), static_cast<size_t>(parts)), "xnn_setup (all parts)"); !s)
    return s.error();
  return LiveOperator(pool, std::move(*op), std::move(setup), parts);
}

Result<LiveOperator> live_linear_f32(const ops::xnn::ThreadPool& pool, const Tensor& input, const Tensor& weights,
                                     const Tensor* bias, const Tensor& output, bool relu) {
  if (Status s = ops::check_linear(input, weights, bias, output, DType::kF32, DType::kF32, DType::kF32); !s)
    return s.error();
  if (input.shape.rank < 2) return Error{"live linear: the input needs a parts dimension before its features"};
  const auto in = static_cast<size_t>(weights.shape[1]), out = static_cast<size_t>(weights.shape[0]);
  const auto parts = input.shape[0];
  const auto rows_per_part = static_cast<size_t>(input.shape.elements() / std::max<int64_t>(parts, 1)) / in;
  xnn_operator_t raw = nullptr;
  const xnn_status cs = xnn_create_fully_connected_nc_f32(
      in, out, in, out, weights.as<const float>(), bias ? bias->as<const float>() : nullptr,
      relu ? 0.0f : -std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(), 0, &raw);
  const float* x = input.as<const float>();
  float* y = output.as<float>();
  pthreadpool_t threads = pool.get();
  return adopt_live(pool, cs, raw, "xnn_create_fully_connected_nc_f32",
                    [=](xnn_operator_t op, size_t n) {
                      return xnn_setup_fully_connected_nc_f32(op, n * rows_per_part, x, y, threads);
                    },
                    static_cast<int>(parts));
}

Result<LiveOperator> live_conv2d_f32(const ops::xnn::ThreadPool& pool, const ops::Conv2dParams& p,
                                     const Tensor& input, const Tensor& weights, const Tensor* bias,
                                     const Tensor& output) {
  if (Status s = ops::check_conv2d(p, input, weights, bias, output, DType::kF32, DType::kF32, DType::kF32); !s)
    return s.error();
  auto u = [](int64_t v) { return static_cast<uint32_t>(v); };
  const auto cin = static_cast<size_t>(input.shape[3]), cout = static_cast<size_t>(weights.shape[0]);
  xnn_operator_t raw = nullptr;
  const xnn_status cs = xnn_create_convolution2d_nhwc_f32(
      u(p.pad_top), u(p.pad_right), u(p.pad_bottom), u(p.pad_left), u(weights.shape[1]), u(weights.shape[2]),
      u(p.stride_h), u(p.stride_w), u(p.dilation_h), u(p.dilation_w), u(p.groups),
      static_cast<size_t>(weights.shape[3]), cout / static_cast<size_t>(p.groups), cin, cout,
      weights.as<const float>(), bias ? bias->as<const float>() : nullptr,
      p.relu ? 0.0f : -std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(), 0, &raw);
  const auto h = static_cast<size_t>(input.shape[1]), w = static_cast<size_t>(input.shape[2]);
  const float* x = input.as<const float>();
  float* y = output.as<float>();
  pthreadpool_t threads = pool.get();
  return adopt_live(pool, cs, raw, "xnn_create_convolution2d_nhwc_f32",
                    [=](xnn_operator_t op, size_t n) {
                      return xnn_setup_convolution2d_nhwc_f32(op, n, h, w, x, y, threads);
                    },
                    static_cast<int>(input.shape[0]));
}

// Rows of `width` values per part of a [parts, ...] view.
static size_t rows_per_part(const Tensor& t, int64_t width) {
  const int64_t parts = std::max<int64_t>(t.shape[0], 1);
  return static_cast<size_t>(t.shape.elements() / parts / std::max<int64_t>(width, 1));
}

Result<LiveOperator> live_quantize_f32(const ops::xnn::ThreadPool& pool, const Tensor& input, const Tensor& output) {
  if (Status s = ops::check_convert(input, output, DType::kF32, DType::kI8); !s) return s.error();
  const int64_t c = input.shape[input.shape.rank - 1];
  const size_t rows = rows_per_part(input, c);
  xnn_operator_t raw = nullptr;
  const xnn_status cs =
      xnn_create_convert_nc_f32_qs8(static_cast<size_t>(c), static_cast<size_t>(c), static_cast<size_t>(c),
                                    output.quant.scale, static_cast<int8_t>(output.quant.zero_point), -128, 127, 0, &raw);
  const float* x = input.as<const float>();
  int8_t* y = output.as<int8_t>();
  pthreadpool_t threads = pool.get();
  return adopt_live(pool, cs, raw, "xnn_create_convert_nc_f32_qs8",
                    [=](xnn_operator_t op, size_t n) { return xnn_setup_convert_nc_f32_qs8(op, n * rows, x, y, threads); },
                    static_cast<int>(input.shape[0]));
}

Result<LiveOperator> live_dequantize_f32(const ops::xnn::ThreadPool& pool, const Tensor& input, const Tensor& output) {
  if (Status s = ops::check_convert(input, output, DType::kI8, DType::kF32); !s) return s.error();
  const int64_t c = input.shape[input.shape.rank - 1];
  const size_t rows = rows_per_part(input, c);
  xnn_operator_t raw = nullptr;
  const xnn_status cs =
      xnn_create_convert_nc_qs8_f32(static_cast<size_t>(c), static_cast<size_t>(c), static_cast<size_t>(c),
                                    input.quant.scale, static_cast<int8_t>(input.quant.zero_point), 0, &raw);
  const int8_t* x = input.as<const int8_t>();
  float* y = output.as<float>();
  pthreadpool_t threads = pool.get();
  return adopt_live(pool, cs, raw, "xnn_create_convert_nc_qs8_f32",
                    [=](xnn_operator_t op, size_t n) { return xnn_setup_convert_nc_qs8_f32(op, n * rows, x, y, threads); },
                    static_cast<int>(input.shape[0]));
}

// A qc8 convolution whose batch is set up per part count: `pixels` images of (h, w) per part.
static Result<LiveOperator> live_qc8(const ops::xnn::ThreadPool& pool, const ops::Conv2dParams& p, size_t kh, size_t kw,
                                     size_t cin, size_t cout, size_t per_part, size_t h, size_t w, const Tensor& input,
                                     const Tensor& weights, const Tensor* bias, const Tensor& output) {
  if (Status s = ops::check_quantization(input, weights, output, "live qc8"); !s) return s.error();
  auto u = [](int64_t v) { return static_cast<uint32_t>(v); };
  const int32_t out_zp = output.quant.zero_point;
  xnn_operator_t raw = nullptr;
  const xnn_status cs = xnn_create_convolution2d_nhwc_qc8(
      u(p.pad_top), u(p.pad_right), u(p.pad_bottom), u(p.pad_left), u(static_cast<int64_t>(kh)),
      u(static_cast<int64_t>(kw)), u(p.stride_h), u(p.stride_w), u(p.dilation_h), u(p.dilation_w), u(p.groups),
      cin / static_cast<size_t>(p.groups), cout / static_cast<size_t>(p.groups), cin, cout,
      static_cast<int8_t>(input.quant.zero_point), input.quant.scale, weights.quant.channel_scales,
      weights.as<const int8_t>(), bias ? bias->as<const int32_t>() : nullptr, static_cast<int8_t>(out_zp),
      output.quant.scale, static_cast<int8_t>(p.relu ? out_zp : -128), int8_t{127}, 0, &raw);
  const int8_t* x = input.as<const int8_t>();
  int8_t* y = output.as<int8_t>();
  pthreadpool_t threads = pool.get();
  return adopt_live(pool, cs, raw, "xnn_create_convolution2d_nhwc_qc8",
                    [=](xnn_operator_t op, size_t n) {
                      return xnn_setup_convolution2d_nhwc_qc8(op, n * per_part, h, w, x, y, threads);
                    },
                    static_cast<int>(input.shape[0]));
}

Result<LiveOperator> live_linear_qc8(const ops::xnn::ThreadPool& pool, const Tensor& input, const Tensor& weights,
                                     const Tensor* bias, const Tensor& output, bool relu) {
  if (Status s = ops::check_linear(input, weights, bias, output, DType::kI8, DType::kI8, DType::kI32); !s)
    return s.error();
  if (input.shape.rank < 2) return Error{"live linear: the input needs a parts dimension before its features"};
  const int64_t in = weights.shape[1], out = weights.shape[0];
  Tensor w = weights;
  w.shape = Shape{out, 1, 1, in};
  ops::Conv2dParams p;
  p.relu = relu;
  return live_qc8(pool, p, 1, 1, static_cast<size_t>(in), static_cast<size_t>(out),
                  rows_per_part(input, in), 1, 1, input, w, bias, output);
}

Result<LiveOperator> live_conv2d_qc8(const ops::xnn::ThreadPool& pool, const ops::Conv2dParams& p,
                                     const Tensor& input, const Tensor& weights, const Tensor* bias,
                                     const Tensor& output) {
  if (Status s = ops::check_conv2d(p, input, weights, bias, output, DType::kI8, DType::kI8, DType::kI32); !s)
    return s.error();
  return live_qc8(pool, p, static_cast<size_t>(weights.shape[1]), static_cast<size_t>(weights.shape[2]),
                  static_cast<size_t>(input.shape[3]), static_cast<size_t>(weights.shape[0]), 1,
                  static_cast<size_t>(input.shape[1]), static_cast<size_t>(input.shape[2]), input, weights, bias, output);
}

}  // namespace dfgap::engine::graph
