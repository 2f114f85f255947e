#include "model/engine/ops/xnnpack/linear.h"

#include <limits>

#include "model/engine/ops/xnnpack/conv2d.h"

namespace dfgap::engine::ops::xnn {

Result<Operator> linear_f32(const ThreadPool& pool, const Tensor& input, const Tensor& weights,
                            const Tensor* bias, const Tensor& output, bool relu) {
  if (Status s = check_linear(input, weights, bias, output, DType::kF32, DType::kF32, DType::kF32); !s)
    return s.error();
  const auto in = static_cast<size_t>(weights.shape[1]), out = static_cast<size_t>(weights.shape[0]);
  const auto rows = static_cast<size_t>(input.shape.elements()) / in;
  xnn_operator_t raw = nullptr;
  const xnn_status cs = xnn_create_fully_connected_nc_f32(
      in, out, in, out, weights.as<const float>(), bias ? bias->as<const float>() : nullptr,
      relu ? 0.0f : -std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(), 0, &raw);
  return set_up_operator(pool, cs, raw, "xnn_create_fully_connected_nc_f32", "xnn_setup_fully_connected_nc_f32",
                         [&](xnn_operator_t op) {
                           return xnn_setup_fully_connected_nc_f32(op, rows, input.as<const float>(),
                                                                   output.as<float>(), pool.get());
                         });
}

Result<Operator> linear_qc8(const ThreadPool& pool, const Tensor& input, const Tensor& weights,
                            const Tensor* bias, const Tensor& output, bool relu) {
  if (Status s = check_linear(input, weights, bias, output, DType::kI8, DType::kI8, DType::kI32); !s)
    return s.error();
  const int64_t in = weights.shape[1], out = weights.shape[0], rows = input.shape.elements() / in;
  Tensor x = input, w = weights, y = output;
  x.shape = Shape{1, rows, 1, in};
  w.shape = Shape{out, 1, 1, in};
  y.shape = Shape{1, rows, 1, out};
  Conv2dParams p;
  p.relu = relu;
  return conv2d_qc8(pool, p, x, w, bias, y);
}

}  // namespace dfgap::engine::ops::xnn
