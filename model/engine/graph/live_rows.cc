#include "model/engine/graph/live_rows.h"

#include <algorithm>
#include <memory>

#include "model/engine/ops/linear.h"
#include "model/engine/ops/xnnpack/conv2d.h"
#include "model/engine/ops/xnnpack/linear.h"

namespace dfgap::engine::graph {
namespace {

// The first `rows` rows of a batch-major view.
Tensor first_rows(const Tensor& t, int64_t rows) {
  Tensor v = t;
  v.shape[0] = rows;
  return v;
}

Status check_count(const Tensor& count, const std::string& name) {
  if (count.dtype != DType::kI32 || !(count.shape == Shape{1})) return Error{name + ": the count must be int32 [1]"};
  return Status::Ok();
}

}  // namespace

int64_t live_rows(const Tensor& count, int64_t rows) {
  return std::clamp<int64_t>(*count.as<const int32_t>(), 0, rows);
}

Result<TensorId> live_rows_linear(Layers& l, const std::string& name, const Tensor& weight, const Tensor& bias,
                                  TensorId x, TensorId count, bool relu) {
  const Shape& in = l.graph.shape(x);
  const int64_t per_row = in.rank >= 2 ? in.elements() / in[0] : 0;
  if (weight.shape.rank != 2 || per_row != weight.shape[1])
    return Error{name + ".weight: does not take the " + std::to_string(per_row) + " inputs per row of " +
                 l.graph.name(x)};
  if (!(bias.shape == Shape{weight.shape[0]}))
    return Error{name + ".bias: expected " + std::to_string(weight.shape[0]) + " values"};
  const TensorId y = l.graph.tensor(name, Shape{in[0], weight.shape[0]});
  const ops::xnn::ThreadPool* pool = l.xnnpack;
  l.graph.step_at_build(name, {x, count}, {y}, [=](std::span<const Tensor> v) -> Result<Step> {
    const Tensor &yv = v[static_cast<size_t>(y)], &cv = v[static_cast<size_t>(count)];
    Tensor xv = v[static_cast<size_t>(x)];
    xv.shape = Shape{yv.shape[0], per_row};  // each row flattened, as torch.flatten(start_dim=1)
    if (Status s = check_count(cv, name); !s) return s.error();
    if (pool != nullptr) {
      Result<ops::xnn::Operator> op = ops::xnn::linear_f32(*pool, xv, weight, &bias, yv, relu);
      if (!op) return with_context(name, op.error());
      auto shared = std::make_shared<ops::xnn::Operator>(std::move(*op));
      return Step([shared](std::span<const Tensor>) { return shared->run(); });
    }
    if (Status s = ops::check_linear(xv, weight, &bias, yv, DType::kF32, DType::kF32, DType::kF32); !s)
      return with_context(name, s.error());
    return Step([=](std::span<const Tensor>) {
      const int64_t n = live_rows(cv, xv.shape[0]);
      if (n == 0) return Status::Ok();  // the kernels refuse empty views
      return ops::linear_ref(first_rows(xv, n), weight, &bias, first_rows(yv, n), relu);
    });
  });
  return y;
}

Result<TensorId> live_rows_conv(Layers& l, const std::string& name, const Tensor& weight, const Tensor& bias,
                                TensorId x, TensorId count, ops::Conv2dParams p) {
  const Shape& in = l.graph.shape(x);
  if (weight.shape.rank != 4 || in.rank != 4 || in[3] != weight.shape[3] * p.groups)
    return Error{name + ".weight: does not take the " + std::to_string(in[in.rank - 1]) + " channels of " +
                 l.graph.name(x)};
  if (!(bias.shape == Shape{weight.shape[0]}))
    return Error{name + ".bias: expected " + std::to_string(weight.shape[0]) + " values"};
  Result<Shape> out = ops::conv2d_output_shape(p, in, weight.shape);
  if (!out) return with_context(name, out.error());
  const TensorId y = l.graph.tensor(name, *out);
  const ops::xnn::ThreadPool* pool = l.xnnpack;
  l.graph.step_at_build(name, {x, count}, {y}, [=](std::span<const Tensor> v) -> Result<Step> {
    const Tensor &xv = v[static_cast<size_t>(x)], &yv = v[static_cast<size_t>(y)], &cv = v[static_cast<size_t>(count)];
    if (Status s = check_count(cv, name); !s) return s.error();
    if (pool != nullptr) {
      Result<ops::xnn::Operator> op = ops::xnn::conv2d_f32(*pool, p, xv, weight, &bias, yv);
      if (!op) return with_context(name, op.error());
      // Shared: a Step must be copyable, the operator is not.
      auto shared = std::make_shared<ops::xnn::Operator>(std::move(*op));
      return Step([shared](std::span<const Tensor>) { return shared->run(); });
    }
    if (Status s = ops::check_conv2d(p, xv, weight, &bias, yv, DType::kF32, DType::kF32, DType::kF32); !s)
      return with_context(name, s.error());
    return Step([=](std::span<const Tensor>) {
      const int64_t n = live_rows(cv, xv.shape[0]);
      if (n == 0) return Status::Ok();
      return ops::conv2d_ref(p, first_rows(xv, n), weight, &bias, first_rows(yv, n));
    });
  });
  return y;
}

}  // namespace dfgap::engine::graph
