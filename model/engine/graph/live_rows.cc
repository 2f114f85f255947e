#include "model/engine/graph/live_rows.h"

#include <algorithm>
#include <memory>

#include "model/engine/graph/int8_layer.h"
#include "model/engine/graph/live_parts.h"
#include "model/engine/ops/convert.h"
#include "model/engine/ops/linear.h"
#include "model/engine/ops/quantized.h"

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

// The float kernel of a layer over views checked at build: (x, y) of the live rows.
using RowKernel = std::function<Status(const Tensor& x, const Tensor& y)>;
using BatchOperator = std::function<Result<LiveOperator>(const Tensor& x, const Tensor& y)>;

// One layer over live rows: the XNNPACK operator set up again for the count when it changed
// (live_parts.h's LiveOperator, the rows being its parts), or the reference kernel over the
// first count rows. `check` validates the views once at build.
void add_live_step(Layers& l, const std::string& name, TensorId x, TensorId y, TensorId count, Shape x_view,
                   std::function<Status(const Tensor&, const Tensor&)> check, BatchOperator xnn, RowKernel ref) {
  const bool on_xnnpack = l.xnnpack != nullptr;
  l.graph.step_at_build(name, {x, count}, {y}, [=](std::span<const Tensor> v) -> Result<Step> {
    const Tensor &yv = v[static_cast<size_t>(y)], &cv = v[static_cast<size_t>(count)];
    Tensor xv = v[static_cast<size_t>(x)];
    xv.shape = x_view;
    if (Status s = check_count(cv, name); !s) return s.error();
    if (on_xnnpack) {
      Result<LiveOperator> op = xnn(xv, yv);
      if (!op) return with_context(name, op.error());
      auto shared = std::make_shared<LiveOperator>(std::move(*op));  // a Step is copyable
      const int64_t rows = xv.shape[0];
      return Step([shared, cv, rows](std::span<const Tensor>) {
        return shared->run(static_cast<int>(live_rows(cv, rows)));
      });
    }
    if (Status s = check(xv, yv); !s) return with_context(name, s.error());
    return Step([=](std::span<const Tensor>) {
      const int64_t n = live_rows(cv, xv.shape[0]);
      if (n == 0) return Status::Ok();  // the kernels refuse empty views
      return ref(first_rows(xv, n), first_rows(yv, n));
    });
  });
}

// An int8 layer over live rows: quantize the input, the int8 kernel, dequantize the output.
Result<TensorId> add_live_int8(Layers& l, const std::string& name, const DenseWeights& w, TensorId x, TensorId count,
                               const Shape& x_view, const Shape& y_shape, BatchOperator xnn_kernel, RowKernel ref_kernel,
                               std::function<Status(const Tensor&, const Tensor&)> check) {
  Result<Int8LayerQuantization> q = int8_layer_quantization(l.weights.file().config(), w.module);
  if (!q) return q.error();
  const Tensor in_t{DType::kI8, x_view, nullptr, q->input}, out_t{DType::kI8, y_shape, nullptr, q->output};
  if (Status s = ops::check_quantization(in_t, w.weight, out_t, w.module.c_str()); !s) return s.error();
  const ops::xnn::ThreadPool* pool = l.xnnpack;
  const TensorId xq = l.graph.tensor(name + ".input_q", l.graph.shape(x), DType::kI8, q->input);
  const Shape x_shape = l.graph.shape(x);
  add_live_step(
      l, name + ".quantize", x, xq, count, x_shape,
      [](const Tensor& a, const Tensor& b) { return ops::check_convert(a, b, DType::kF32, DType::kI8); },
      [=](const Tensor& a, const Tensor& b) { return live_quantize_f32(*pool, a, b); },
      [](const Tensor& a, const Tensor& b) { return ops::quantize_ref(a, b); });
  const TensorId yq = l.graph.tensor(name + ".q", y_shape, DType::kI8, q->output);
  add_live_step(l, name, xq, yq, count, x_view, check, xnn_kernel, ref_kernel);
  const TensorId y = l.graph.tensor(name, y_shape);
  add_live_step(
      l, name + ".dequantize", yq, y, count, y_shape,
      [](const Tensor& a, const Tensor& b) { return ops::check_convert(a, b, DType::kI8, DType::kF32); },
      [=](const Tensor& a, const Tensor& b) { return live_dequantize_f32(*pool, a, b); },
      [](const Tensor& a, const Tensor& b) { return ops::dequantize_ref(a, b); });
  return y;
}

bool is_int8(const DenseWeights& w) { return w.weight.dtype == DType::kI8; }

}  // namespace

int64_t live_rows(const Tensor& count, int64_t rows) {
  return std::clamp<int64_t>(*count.as<const int32_t>(), 0, rows);
}

Result<DenseWeights> dense_weights(const Layers& l, const std::string& module, int rank) {
  const TensorEntry* e = l.weights.file().find(module + ".weight");
  DenseWeights d{module, {}, {}, {}};
  if (e != nullptr && e->dtype == DType::kI8) {
    Result<Tensor> w = l.weights.tensor(module + ".weight");
    if (!w) return w.error();
    if (w->quant.channel_scales == nullptr || w->quant.axis != 0)
      return Error{module + ".weight: int8 weights must be quantized per output channel"};
    Result<Tensor> b = l.weights.tensor(module + ".bias");
    if (!b) return b.error();
    if (b->dtype != DType::kI32) return Error{module + ".bias: an int8 layer needs i32 biases"};
    d.weight = *w;
    d.bias = *b;
  } else {
    Result<Tensor> w = l.weight(module + ".weight");
    if (!w) return w.error();
    Result<Tensor> b = l.weight(module + ".bias");
    if (!b) return b.error();
    d.weight = *w;
    d.bias = *b;
  }
  if (d.weight.shape.rank != rank)
    return Error{module + ".weight: expected " + std::to_string(rank) + " dimensions"};
  if (!(d.bias.shape == Shape{d.weight.shape[0]}))
    return Error{module + ".bias: expected " + std::to_string(d.weight.shape[0]) + " values"};
  return d;
}

Result<TensorId> live_rows_linear(Layers& l, const std::string& name, const DenseWeights& w, TensorId x, TensorId count,
                                  bool relu) {
  const Shape in = l.graph.shape(x);
  const int64_t per_row = in.rank >= 2 ? in.elements() / in[0] : 0;
  if (w.weight.shape.rank != 2 || per_row != w.weight.shape[1])
    return Error{w.module + ".weight: does not take the " + std::to_string(per_row) + " inputs per row of " +
                 l.graph.name(x)};
  const Shape x_view{in[0], per_row};  // each row flattened, as torch.flatten(start_dim=1)
  const Shape y_shape{in[0], w.weight.shape[0]};
  const Tensor weight = w.weight, bias = w.bias;
  const ops::xnn::ThreadPool* pool = l.xnnpack;
  if (is_int8(w))
    return add_live_int8(
        l, name, w, x, count, x_view, y_shape,
        [=](const Tensor& a, const Tensor& b) { return live_linear_qc8(*pool, a, weight, &bias, b, relu); },
        [=](const Tensor& a, const Tensor& b) { return ops::linear_q8_ref(a, weight, &bias, b, relu); },
        [=](const Tensor& a, const Tensor& b) {
          return ops::check_linear(a, weight, &bias, b, DType::kI8, DType::kI8, DType::kI32);
        });
  const TensorId y = l.graph.tensor(name, y_shape);
  if (l.quantizable != nullptr)
    l.quantizable->push_back({w.module, "", true, x, y, l.graph.step_count(), {}, weight, bias, count, w.columns_from_file});
  add_live_step(
      l, name, x, y, count, x_view,
      [=](const Tensor& a, const Tensor& b) {
        return ops::check_linear(a, weight, &bias, b, DType::kF32, DType::kF32, DType::kF32);
      },
      [=](const Tensor& a, const Tensor& b) { return live_linear_f32(*pool, a, weight, &bias, b, relu); },
      [=](const Tensor& a, const Tensor& b) { return ops::linear_ref(a, weight, &bias, b, relu); });
  return y;
}

Result<TensorId> live_rows_conv(Layers& l, const std::string& name, const DenseWeights& w, TensorId x, TensorId count,
                                ops::Conv2dParams p) {
  const Shape in = l.graph.shape(x);
  if (w.weight.shape.rank != 4 || in.rank != 4 || in[3] != w.weight.shape[3] * p.groups)
    return Error{w.module + ".weight: does not take the " + std::to_string(in[in.rank - 1]) + " channels of " +
                 l.graph.name(x)};
  Result<Shape> out = ops::conv2d_output_shape(p, in, w.weight.shape);
  if (!out) return with_context(name, out.error());
  const Tensor weight = w.weight, bias = w.bias;
  const ops::xnn::ThreadPool* pool = l.xnnpack;
  if (is_int8(w))
    return add_live_int8(
        l, name, w, x, count, in, *out,
        [=](const Tensor& a, const Tensor& b) { return live_conv2d_qc8(*pool, p, a, weight, &bias, b); },
        [=](const Tensor& a, const Tensor& b) { return ops::conv2d_q8_ref(p, a, weight, &bias, b); },
        [=](const Tensor& a, const Tensor& b) {
          return ops::check_conv2d(p, a, weight, &bias, b, DType::kI8, DType::kI8, DType::kI32);
        });
  const TensorId y = l.graph.tensor(name, *out);
  if (l.quantizable != nullptr)
    l.quantizable->push_back({w.module, "", false, x, y, l.graph.step_count(), p, weight, bias, count, {}});
  add_live_step(
      l, name, x, y, count, in,
      [=](const Tensor& a, const Tensor& b) {
        return ops::check_conv2d(p, a, weight, &bias, b, DType::kF32, DType::kF32, DType::kF32);
      },
      [=](const Tensor& a, const Tensor& b) { return live_conv2d_f32(*pool, p, a, weight, &bias, b); },
      [=](const Tensor& a, const Tensor& b) { return ops::conv2d_ref(p, a, weight, &bias, b); });
  return y;
}

}  // namespace dfgap::engine::graph
