#include "model/engine/graph/int8_layer.h"

#include <cmath>
#include <memory>

#include "model/engine/graph/backend.h"
#include "model/engine/ops/convert.h"
#include "model/engine/ops/quantized.h"
#include "model/engine/ops/xnnpack/conv2d.h"
#include "model/engine/ops/xnnpack/convert.h"
#include "model/engine/ops/xnnpack/linear.h"
#include "model/engine/ops/linear.h"

namespace dfgap::engine::graph {
namespace {

Result<Quantization> activation(const nlohmann::json& entry, const std::string& where) {
  if (!entry.is_object()) return Error{where + " is not an object"};
  const auto scale = entry.find("scale");
  const auto zp = entry.find("zero_point");
  if (scale == entry.end() || !scale->is_number()) return Error{where + ".scale is missing or not a number"};
  if (zp == entry.end() || !zp->is_number_integer()) return Error{where + ".zero_point is missing or not an integer"};
  const float s = static_cast<float>(scale->get<double>());
  if (!(s > 0.0f) || !std::isfinite(s)) return Error{where + ".scale is " + scale->dump() + "; it must be finite and > 0"};
  const int64_t z = zp->get<int64_t>();
  if (z < -128 || z > 127) return Error{where + ".zero_point is " + std::to_string(z) + "; it must be in [-128, 127]"};
  return Quantization{s, static_cast<int32_t>(z), nullptr, 0};
}

}  // namespace

Result<Int8LayerQuantization> int8_layer_quantization(const nlohmann::json& config, const std::string& layer) {
  const std::string where = "model config int8.layers." + layer;
  const auto int8 = config.find("int8");
  if (int8 == config.end() || !int8->is_object() || !int8->contains("layers") || !(*int8)["layers"].is_object())
    return Error{layer + ".weight is int8 but the model config has no int8.layers section"};
  const auto& layers = (*int8)["layers"];
  const auto it = layers.find(layer);
  if (it == layers.end()) return Error{layer + ".weight is int8 but " + where + " is missing"};
  if (!it->is_object()) return Error{where + " is not an object"};
  Result<Quantization> in = activation(it->contains("input") ? (*it)["input"] : nlohmann::json(), where + ".input");
  if (!in) return in.error();
  Result<Quantization> out = activation(it->contains("output") ? (*it)["output"] : nlohmann::json(), where + ".output");
  if (!out) return out.error();
  return Int8LayerQuantization{*in, *out};
}

namespace {

struct Int8Weights {
  Tensor weights;
  Tensor bias;  // data null when the file has none
  Int8LayerQuantization q;
};

// The layer's i8 weights, i32 bias and activation quantization, checked.
Result<Int8Weights> int8_weights(const Layers& l, const std::string& m, const std::string& bn, int rank) {
  const ModelFile& file = l.weights.file();
  if (!bn.empty() && file.find(bn + ".running_mean") != nullptr)
    return Error{m + ".weight is int8 but the batch norm " + bn + " is still in the file (the quantizer folds it)"};
  Result<Tensor> w = l.weights.tensor(m + ".weight");
  if (!w) return w.error();
  if (w->shape.rank != rank) return Error{m + ".weight: expected " + std::to_string(rank) + " dimensions"};
  if (w->quant.channel_scales == nullptr || w->quant.axis != 0)
    return Error{m + ".weight: int8 weights must be quantized per output channel"};
  const int64_t cout = w->shape[0];
  Tensor bias{DType::kI32, Shape{cout}, nullptr, {}};
  if (file.find(m + ".bias") != nullptr) {
    Result<Tensor> b = l.weights.tensor(m + ".bias");
    if (!b) return b.error();
    if (b->dtype != DType::kI32 || !(b->shape == Shape{cout}))
      return Error{m + ".bias: an int8 layer needs " + std::to_string(cout) + " i32 biases"};
    bias = *b;
  }
  Result<Int8LayerQuantization> q = int8_layer_quantization(file.config(), m);
  if (!q) return q.error();
  return Int8Weights{*w, bias, *q};
}

// The input's quantize step, `kernel` (made at build on XNNPACK or a reference step), the
// output's dequantize step; returns the float output.
using Int8Kernel = std::function<Result<Step>(const Tensor& xq, const Tensor& yq)>;
TensorId add_int8_steps(Layers& l, const std::string& m, TensorId x, const Shape& out_shape, const Int8LayerQuantization& q,
                        Int8Kernel kernel) {
  const TensorId xq = l.graph.tensor(m + ".input_q", l.graph.shape(x), DType::kI8, q.input);
  add_backend_step(
      l, m + ".quantize", {x}, {xq},
      [=](const ops::xnn::ThreadPool& pool, std::span<const Tensor> v) {
        return ops::xnn::quantize_f32(pool, at(v, x), at(v, xq));
      },
      [=](std::span<const Tensor> v) { return ops::quantize_ref(at(v, x), at(v, xq)); });
  const TensorId yq = l.graph.tensor(m + ".q", out_shape, DType::kI8, q.output);
  l.graph.step_at_build(m, {xq}, {yq}, [=](std::span<const Tensor> v) { return kernel(at(v, xq), at(v, yq)); });
  const TensorId y = l.graph.tensor(m, out_shape);
  add_backend_step(
      l, m + ".dequantize", {yq}, {y},
      [=](const ops::xnn::ThreadPool& pool, std::span<const Tensor> v) {
        return ops::xnn::dequantize_f32(pool, at(v, yq), at(v, y));
      },
      [=](std::span<const Tensor> v) { return ops::dequantize_ref(at(v, yq), at(v, y)); });
  return y;
}

}  // namespace

Result<TensorId> add_int8_conv(Layers& l, const std::string& conv, const std::string& bn, TensorId x,
                               ops::Conv2dParams p) {
  Result<Int8Weights> iw = int8_weights(l, conv, bn, 4);
  if (!iw) return iw.error();
  const Tensor w = iw->weights, bias = iw->bias;
  const int64_t cout = w.shape[0];
  const Shape in_shape = l.graph.shape(x);
  if (in_shape.rank != 4 || in_shape[3] != w.shape[3] * p.groups || cout % p.groups)
    return Error{conv + ".weight (groups " + std::to_string(p.groups) + ") does not take the " +
                 std::to_string(in_shape[in_shape.rank - 1]) + " channels of " + l.graph.name(x)};
  Result<Shape> out_shape = ops::conv2d_output_shape(p, in_shape, w.shape);
  if (!out_shape) return with_context(conv, out_shape.error());
  const Tensor in_t{DType::kI8, in_shape, nullptr, iw->q.input}, out_t{DType::kI8, *out_shape, nullptr, iw->q.output};
  if (Status s = ops::check_quantization(in_t, w, out_t, conv.c_str()); !s) return s.error();
  const bool biased = bias.data != nullptr;
  const ops::xnn::ThreadPool* pool = l.xnnpack;
  return add_int8_steps(l, conv, x, *out_shape, iw->q, [=](const Tensor& xq, const Tensor& yq) -> Result<Step> {
    if (pool != nullptr) {
      Result<ops::xnn::Operator> op = ops::xnn::conv2d_qc8(*pool, p, xq, w, biased ? &bias : nullptr, yq);
      if (!op) return op.error();
      return operator_step(std::move(*op));
    }
    if (Status s = ops::check_conv2d(p, xq, w, biased ? &bias : nullptr, yq, DType::kI8, DType::kI8, DType::kI32); !s)
      return s.error();
    return Step([=](std::span<const Tensor>) { return ops::conv2d_q8_ref(p, xq, w, biased ? &bias : nullptr, yq); });
  });
}

Result<TensorId> add_int8_linear(Layers& l, const std::string& fc, const std::string& bn, TensorId x) {
  Result<Int8Weights> iw = int8_weights(l, fc, bn, 2);
  if (!iw) return iw.error();
  const Tensor w = iw->weights, bias = iw->bias;
  Shape out_shape = l.graph.shape(x);
  if (out_shape[out_shape.rank - 1] != w.shape[1])
    return Error{fc + ".weight: does not take " + std::to_string(out_shape[out_shape.rank - 1]) + " inputs"};
  out_shape[out_shape.rank - 1] = w.shape[0];
  const Tensor in_t{DType::kI8, l.graph.shape(x), nullptr, iw->q.input}, out_t{DType::kI8, out_shape, nullptr, iw->q.output};
  if (Status s = ops::check_quantization(in_t, w, out_t, fc.c_str()); !s) return s.error();
  const bool biased = bias.data != nullptr;
  const ops::xnn::ThreadPool* pool = l.xnnpack;
  return add_int8_steps(l, fc, x, out_shape, iw->q, [=](const Tensor& xq, const Tensor& yq) -> Result<Step> {
    if (pool != nullptr) {
      Result<ops::xnn::Operator> op = ops::xnn::linear_qc8(*pool, xq, w, biased ? &bias : nullptr, yq);
      if (!op) return op.error();
      return operator_step(std::move(*op));
    }
    if (Status s = ops::check_linear(xq, w, biased ? &bias : nullptr, yq, DType::kI8, DType::kI8, DType::kI32); !s)
      return s.error();
    return Step([=](std::span<const Tensor>) { return ops::linear_q8_ref(xq, w, biased ? &bias : nullptr, yq); });
  });
}

}  // namespace dfgap::engine::graph
