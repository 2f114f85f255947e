#include "model/engine/graph/vit.h"

#include <memory>
#include <string>

#include "model/engine/graph/live_parts.h"
#include "model/engine/graph/live_rows.h"
#include "model/engine/ops/attention.h"
#include "model/engine/ops/check.h"
#include "model/engine/ops/conv2d.h"
#include "model/engine/ops/quantized.h"

namespace dfgap::engine::graph {
namespace {

// The 14 x 14 stride 14 convolution over the live crops; an i8 weight in the file (the
// quantizer's, int8_layer.h) runs it as int8 between the float crops and patch features.
Result<TensorId> patch_embed(LiveLayers& l, TensorId crops, int patch) {
  const std::string name = "pose.vit.patch_embed";
  Result<DenseWeights> w = dense_weights(l.layers, name, 4);
  if (!w) return w.error();
  if (w->weight.shape[1] != patch || w->weight.shape[2] != patch)
    return Error{name + ".weight: not a " + std::to_string(patch) + "x" + std::to_string(patch) + " OHWI convolution"};
  ops::Conv2dParams p;
  p.stride_h = p.stride_w = patch;
  Result<Shape> out = ops::conv2d_output_shape(p, l.graph().shape(crops), w->weight.shape);
  if (!out) return with_context(name, out.error());
  const Tensor wt = w->weight, bt = w->bias;
  const ops::xnn::ThreadPool* pool = l.layers.xnnpack;
  if (wt.dtype == DType::kI8)
    return l.int8_layer(name, crops, *out, wt,
                        {[=](const Tensor& a, const Tensor& b) { return live_conv2d_qc8(*pool, p, a, wt, &bt, b); },
                         [=](const Tensor& a, const Tensor& b) { return ops::conv2d_q8_ref(p, a, wt, &bt, b); },
                         [=](const Tensor& a, const Tensor& b) {
                           return ops::check_conv2d(p, a, wt, &bt, b, DType::kI8, DType::kI8, DType::kI32);
                         }});
  const TensorId y = l.graph().tensor(name, *out);
  if (l.layers.quantizable != nullptr)
    l.layers.quantizable->push_back({name, "", false, crops, y, l.graph().step_count(), p, wt, bt, l.count, {}});
  l.kernel_step(name, crops, y,
                {[=](const Tensor& a, const Tensor& b) { return live_conv2d_f32(*pool, p, a, wt, &bt, b); },
                 [=](const Tensor& a, const Tensor& b) { return ops::conv2d_ref(p, a, wt, &bt, b); },
                 [=](const Tensor& a, const Tensor& b) {
                   return ops::check_conv2d(p, a, wt, &bt, b, DType::kF32, DType::kF32, DType::kF32);
                 }});
  return y;
}

// x[p, 0] = cls + pos[0], x[p, 1 + i] = patch_i + pos[1 + i]: cat([cls, patches]) + pos_embed.
Result<TensorId> tokens(LiveLayers& l, TensorId patches, int dim) {
  Result<Tensor> cls = l.weight("pose.vit.cls_token");
  if (!cls) return cls.error();
  Result<Tensor> pos = l.weight("pose.vit.pos_embed");
  if (!pos) return pos.error();
  const Shape ps = l.graph().shape(patches);
  const int64_t count = ps[1] * ps[2] + 1;
  if (!(cls->shape == Shape{1, 1, dim})) return Error{"pose.vit.cls_token: expected 1x1x" + std::to_string(dim)};
  if (!(pos->shape == Shape{1, count, dim}))
    return Error{"pose.vit.pos_embed: expected 1x" + std::to_string(count) + "x" + std::to_string(dim) +
                 " (one row per token of a " + std::to_string(ps[1]) + "x" + std::to_string(ps[2]) +
                 " patch grid and the CLS token)"};
  const TensorId x = l.graph().tensor("pose.vit.tokens", Shape{ps[0], count, dim});
  const float *c = cls->as<const float>(), *e = pos->as<const float>();
  l.step("pose.vit.tokens", {patches}, {x}, l.check_f32({patches, x}), [=](std::span<const Tensor> v, int parts) {
    const float* in = at(v, patches).as<const float>();
    float* out = at(v, x).as<float>();
    for (int p = 0; p < parts; ++p) {
      float* t = out + int64_t{p} * count * dim;
      for (int64_t d = 0; d < dim; ++d) t[d] = c[d] + e[d];
      const float* src = in + int64_t{p} * (count - 1) * dim;
      for (int64_t i = 0; i < (count - 1) * dim; ++i) t[dim + i] = src[i] + e[dim + i];
    }
    return Status::Ok();
  });
  return x;
}

Status block(LiveLayers& l, const std::string& m, int heads, TensorId x) {
  Result<Tensor> ls1 = l.weight(m + ".ls1.gamma");
  if (!ls1) return ls1.error();
  Result<Tensor> ls2 = l.weight(m + ".ls2.gamma");
  if (!ls2) return ls2.error();
  Result<TensorId> h = l.layernorm(m + ".norm1", kVitNormEps, x);
  if (!h) return h.error();
  Result<TensorId> qkv = l.linear(m + ".attn.qkv", *h);
  if (!qkv) return qkv.error();
  const Shape s = l.graph().shape(x);
  const int64_t tokens = s[1], dim = s[2];
  if (heads < 1 || dim % heads) return Error{m + ": " + std::to_string(dim) + " channels do not split into " + std::to_string(heads) + " heads"};
  const TensorId scratch = l.graph().tensor(m + ".attn.scratch", Shape{tokens * tokens});  // one head's scores
  const TensorId a = l.graph().tensor(m + ".attn", s);
  const TensorId q = *qkv;
  auto run = [=](std::span<const Tensor> v, int parts) {
    return ops::attention(leading(at(v, q), parts), heads, at(v, scratch), leading(at(v, a), parts));
  };
  if (l.graph().shape(q)[2] != 3 * dim) return Error{m + ".attn.qkv: not 3 x " + std::to_string(dim) + " outputs"};
  l.step(m + ".attn", {q}, {scratch, a}, l.check_f32({q, scratch, a}), run);
  Result<TensorId> o = l.linear(m + ".attn.proj", a, &*ls1);
  if (!o) return o.error();
  l.add_into(m + ".residual1", x, *o);
  Result<TensorId> h2 = l.layernorm(m + ".norm2", kVitNormEps, x);
  if (!h2) return h2.error();
  Result<TensorId> f = l.linear(m + ".fc1", *h2);
  if (!f) return f.error();
  l.gelu(m + ".gelu", *f);
  Result<TensorId> o2 = l.linear(m + ".fc2", *f, &*ls2);
  if (!o2) return o2.error();
  l.add_into(m + ".residual2", x, *o2);
  return Status::Ok();
}

}  // namespace

Result<VitOutputs> add_vit(LiveLayers& l, const nlohmann::json& pose, TensorId crops) {
  int size = 0, patch = 0, dim = 0, depth = 0, heads = 0;
  try {
    size = pose.at("crop_size").get<int>();
    patch = pose.at("patch").get<int>();
    dim = pose.at("vit_dim").get<int>();
    depth = pose.at("vit_depth").get<int>();
    heads = pose.at("vit_heads").get<int>();
  } catch (const nlohmann::json::exception& e) {
    return Error{std::string("pose config: ") + e.what()};
  }
  if (patch < 1 || size % patch) return Error{"pose config: crop_size " + std::to_string(size) + " is not a multiple of the patch " + std::to_string(patch)};
  const Shape cs = l.graph().shape(crops);
  if (!(cs == Shape{l.max_parts, size, size, 3}))
    return Error{"pose crops: expected " + std::to_string(l.max_parts) + "x" + std::to_string(size) + "x" +
                 std::to_string(size) + "x3 NHWC"};
  Result<TensorId> pe = patch_embed(l, crops, patch);
  if (!pe) return pe.error();
  if (l.graph().shape(*pe)[3] != dim) return Error{"pose.vit.patch_embed: not " + std::to_string(dim) + " channels"};
  Result<TensorId> x = tokens(l, *pe, dim);
  if (!x) return x.error();
  for (int i = 0; i < depth; ++i)
    if (Status s = block(l, "pose.vit.blocks." + std::to_string(i), heads, *x); !s) return s.error();
  Result<TensorId> y = l.layernorm("pose.vit.norm", kVitNormEps, *x);
  if (!y) return y.error();
  return VitOutputs{*y, size / patch, dim};
}

}  // namespace dfgap::engine::graph
