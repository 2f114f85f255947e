#include "model/engine/graph/live_layers.h"

#include <cstring>
#include <memory>

#include "model/engine/graph/int8_layer.h"
#include "model/engine/graph/live_parts.h"
#include "model/engine/graph/live_rows.h"
#include "model/engine/ops/activation.h"
#include "model/engine/ops/check.h"
#include "model/engine/ops/convert.h"
#include "model/engine/ops/elementwise.h"
#include "model/engine/ops/linear.h"
#include "model/engine/ops/normalization.h"
#include "model/engine/ops/quantized.h"

namespace dfgap::engine::graph {

void LiveLayers::step(std::string name, std::vector<TensorId> reads, std::vector<TensorId> writes, Run check,
                      Run run) {
  reads.push_back(count);
  const TensorId n = count;
  const int max = max_parts;
  graph().step_at_build(std::move(name), std::move(reads), std::move(writes),
                        [=](std::span<const Tensor> views) -> Result<Step> {
                          if (check)
                            if (Status s = check(views, max); !s) return s.error();
                          return Step([=](std::span<const Tensor> v) {
                            const int parts = live_parts(at(v, n), max);
                            return parts > 0 ? run(v, parts) : Status::Ok();
                          });
                        });
}

LiveLayers::Run LiveLayers::check_f32(std::vector<TensorId> ids) const {
  std::vector<Shape> shapes;
  for (TensorId id : ids) shapes.push_back(graph().shape(id));
  return [=](std::span<const Tensor> v, int) -> Status {
    for (size_t i = 0; i < ids.size(); ++i) {
      const Tensor& t = at(v, ids[i]);
      if (Status s = ops::check_tensor(t, DType::kF32, shapes[i].rank, "live step view"); !s) return s;
      if (Status s = ops::check_shape(t, shapes[i], "live step view"); !s) return s;
    }
    return Status::Ok();
  };
}

void LiveLayers::kernel_step(const std::string& name, TensorId x, TensorId y, Kernel k) {
  if (layers.xnnpack != nullptr) {
    graph().step_at_build(name, {x, count}, {y},
                          [=, n = count, max = max_parts](std::span<const Tensor> v) -> Result<Step> {
                            Result<LiveOperator> op = k.xnnpack(at(v, x), at(v, y));
                            if (!op) return with_context(name, op.error());
                            auto shared = std::make_shared<LiveOperator>(std::move(*op));  // a Step is copyable
                            return Step([=](std::span<const Tensor> views) {
                              return shared->run(live_parts(at(views, n), max));
                            });
                          });
    return;
  }
  step(name, {x}, {y},
       [=](std::span<const Tensor> v, int) -> Status {
         if (Status s = k.check(at(v, x), at(v, y)); !s) return with_context(name, s.error());
         return Status::Ok();
       },
       [=](std::span<const Tensor> v, int parts) {
         return k.reference(leading(at(v, x), parts), leading(at(v, y), parts));
       });
}

Result<TensorId> LiveLayers::int8_layer(const std::string& module, TensorId x, const Shape& y_shape,
                                        const Tensor& weight, Kernel k) {
  Result<Int8LayerQuantization> q = int8_layer_quantization(layers.weights.file().config(), module);
  if (!q) return q.error();
  const Tensor in_t{DType::kI8, graph().shape(x), nullptr, q->input}, out_t{DType::kI8, y_shape, nullptr, q->output};
  if (Status s = ops::check_quantization(in_t, weight, out_t, module.c_str()); !s) return s.error();
  const ops::xnn::ThreadPool* pool = layers.xnnpack;
  const TensorId xq = graph().tensor(module + ".input_q", graph().shape(x), DType::kI8, q->input);
  kernel_step(module + ".quantize", x, xq,
              {[=](const Tensor& a, const Tensor& b) { return live_quantize_f32(*pool, a, b); },
               [](const Tensor& a, const Tensor& b) { return ops::quantize_ref(a, b); },
               [](const Tensor& a, const Tensor& b) { return ops::check_convert(a, b, DType::kF32, DType::kI8); }});
  const TensorId yq = graph().tensor(module + ".q", y_shape, DType::kI8, q->output);
  kernel_step(module, xq, yq, std::move(k));
  const TensorId y = graph().tensor(module, y_shape);
  kernel_step(module + ".dequantize", yq, y,
              {[=](const Tensor& a, const Tensor& b) { return live_dequantize_f32(*pool, a, b); },
               [](const Tensor& a, const Tensor& b) { return ops::dequantize_ref(a, b); },
               [](const Tensor& a, const Tensor& b) { return ops::check_convert(a, b, DType::kI8, DType::kF32); }});
  return y;
}

Result<TensorId> LiveLayers::linear(const std::string& fc, TensorId x, const Tensor* row_scale) {
  const TensorEntry* entry = layers.weights.file().find(fc + ".weight");
  const bool int8 = entry != nullptr && entry->dtype == DType::kI8;
  Result<Tensor> w = int8 ? layers.weights.tensor(fc + ".weight") : weight(fc + ".weight");
  if (!w) return w.error();
  Shape out = graph().shape(x);
  if (w->shape.rank != 2 || out[0] != max_parts || out[out.rank - 1] != w->shape[1])
    return Error{fc + ".weight: does not take the " + std::to_string(out[out.rank - 1]) + " features of " +
                 graph().name(x)};
  const int64_t rows = w->shape[0], cols = w->shape[1];
  out[out.rank - 1] = rows;
  if (int8) {
    Result<DenseWeights> q = dense_weights(layers, fc, 2);
    if (!q) return q.error();
    const Tensor wq = q->weight, bq = q->bias;
    const ops::xnn::ThreadPool* pool = layers.xnnpack;
    return int8_layer(fc, x, out, wq,
                      {[=](const Tensor& a, const Tensor& b) { return live_linear_qc8(*pool, a, wq, &bq, b); },
                       [=](const Tensor& a, const Tensor& b) { return ops::linear_q8_ref(a, wq, &bq, b); },
                       [=](const Tensor& a, const Tensor& b) {
                         return ops::check_linear(a, wq, &bq, b, DType::kI8, DType::kI8, DType::kI32);
                       }});
  }
  Tensor bias{DType::kF32, Shape{rows}, nullptr, {}};
  if (layers.weights.file().find(fc + ".bias") != nullptr) {
    Result<Tensor> b = weight(fc + ".bias");
    if (!b) return b.error();
    bias = *b;
  }
  Tensor wt = *w;
  if (row_scale != nullptr) {
    if (!(row_scale->shape == Shape{rows})) return Error{fc + ": the LayerScale does not have " + std::to_string(rows) + " channels"};
    float* wf = graph().weights(static_cast<size_t>(rows * cols));
    float* bf = graph().weights(static_cast<size_t>(rows));
    const float *w0 = w->as<const float>(), *g = row_scale->as<const float>();
    for (int64_t o = 0; o < rows; ++o) {
      for (int64_t i = 0; i < cols; ++i) wf[o * cols + i] = w0[o * cols + i] * g[o];
      bf[o] = bias.data ? bias.as<const float>()[o] * g[o] : 0.0f;
    }
    wt.data = wf;
    bias.data = bf;
  }
  const TensorId y = graph().tensor(fc, out);
  const Tensor* b = bias.data != nullptr ? &bias : nullptr;
  if (layers.quantizable != nullptr)
    layers.quantizable->push_back({fc, "", true, x, y, graph().step_count(), {}, wt, bias, count, {}});
  const ops::xnn::ThreadPool* pool = layers.xnnpack;
  const Tensor bt = bias;
  const bool biased = b != nullptr;
  kernel_step(fc, x, y,
              {[=](const Tensor& a, const Tensor& o) { return live_linear_f32(*pool, a, wt, biased ? &bt : nullptr, o); },
               [=](const Tensor& a, const Tensor& o) { return ops::linear_ref(a, wt, biased ? &bt : nullptr, o); },
               [=](const Tensor& a, const Tensor& o) {
                 return ops::check_linear(a, wt, biased ? &bt : nullptr, o, DType::kF32, DType::kF32, DType::kF32);
               }});
  return y;
}

Result<TensorId> LiveLayers::layernorm(const std::string& norm, float eps, TensorId x) {
  Result<Tensor> g = weight(norm + ".weight");
  if (!g) return g.error();
  Result<Tensor> b = weight(norm + ".bias");
  if (!b) return b.error();
  const TensorId y = graph().tensor(norm, graph().shape(x));
  const Tensor gt = *g, bt = *b;
  auto run = [=](std::span<const Tensor> v, int parts) {
    return ops::layernorm(leading(at(v, x), parts), gt, bt, eps, leading(at(v, y), parts));
  };
  step(norm, {x}, {y}, check_f32({x, y}), run);
  return y;
}

void LiveLayers::gelu(const std::string& name, TensorId a) {
  auto run = [=](std::span<const Tensor> v, int parts) {
    const Tensor t = leading(at(v, a), parts);
    return ops::gelu(t, t);
  };
  step(name, {a}, {a}, check_f32({a}), run);
}

void LiveLayers::add_into(const std::string& name, TensorId a, TensorId b) {
  auto run = [=](std::span<const Tensor> v, int parts) {
    const Tensor t = leading(at(v, a), parts);
    return ops::add_ref(t, leading(at(v, b), parts), t);
  };
  if (!(graph().shape(a) == graph().shape(b))) {  // a wiring error: the build refuses it
    step(name, {a, b}, {a}, [=](std::span<const Tensor>, int) -> Status { return Error{name + ": shapes differ"}; }, run);
    return;
  }
  step(name, {a, b}, {a}, check_f32({a, b}), run);
}

Result<TensorId> LiveLayers::concat(const std::string& name, TensorId a, TensorId b) {
  Shape s = graph().shape(a);
  const Shape sb = graph().shape(b);
  if (s.rank != sb.rank || s[0] != sb[0]) return Error{name + ": " + graph().name(a) + " and " + graph().name(b) + " do not concatenate"};
  s[s.rank - 1] += sb[sb.rank - 1];
  const TensorId y = graph().tensor(name, s);
  auto run = [=](std::span<const Tensor> v, int parts) {
    return ops::concat_channels_ref(leading(at(v, a), parts), leading(at(v, b), parts), leading(at(v, y), parts));
  };
  step(name, {a, b}, {y}, [=](std::span<const Tensor> v, int) { return ops::check_concat(at(v, a), at(v, b), at(v, y)); },
       run);
  return y;
}

}  // namespace dfgap::engine::graph
