#include "model/engine/graph/layers.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>

#include "model/engine/batch_norm_fold.h"
#include "model/engine/graph/backend.h"
#include "model/engine/graph/int8_layer.h"
#include "model/engine/ops/activation.h"
#include "model/engine/ops/elementwise.h"
#include "model/engine/ops/linear.h"
#include "model/engine/ops/normalization.h"
#include "model/engine/ops/pool.h"
#include "model/engine/ops/resize.h"
#include "model/engine/ops/xnnpack/conv2d.h"
#include "model/engine/ops/xnnpack/elementwise.h"
#include "model/engine/ops/xnnpack/linear.h"
#include "model/engine/ops/xnnpack/pool.h"
#include "model/engine/ops/xnnpack/resize.h"

namespace dfgap::engine::graph {
namespace {

std::span<const float> floats(const Tensor& t) {
  return {t.as<const float>(), static_cast<size_t>(t.shape.elements())};
}

// Rows [begin, end) of a tensor read as [rows, c] (c its last dimension).
Tensor channel_rows(const Tensor& t, int64_t c, int64_t begin, int64_t end) {
  Tensor v = t;
  v.shape = Shape{end - begin, c};
  v.data = t.as<float>() + begin * c;
  return v;
}

struct BatchNorm {
  Tensor gamma, beta, mean, var;
};

Result<BatchNorm> batch_norm(const Layers& l, const std::string& bn, int64_t channels) {
  BatchNorm out;
  Tensor* parts[] = {&out.gamma, &out.beta, &out.mean, &out.var};
  const char* suffix[] = {".weight", ".bias", ".running_mean", ".running_var"};
  for (int i = 0; i < 4; ++i) {
    Result<Tensor> t = l.weight(bn + suffix[i]);
    if (!t) return t.error();
    if (t->shape.rank != 1 || t->shape[0] != channels)
      return Error{bn + suffix[i] + ": expected " + std::to_string(channels) + " channels"};
    *parts[i] = *t;
  }
  return out;
}

}  // namespace

Result<Tensor> Layers::weight(const std::string& name) const {
  Result<Tensor> t = weights.tensor(name);
  if (!t) return t.error();
  if (t->dtype != DType::kF32) return Error{name + ": the float graph needs f32 or f16 weights"};
  return t;
}

Result<TensorId> Layers::conv(const std::string& conv, const std::string& bn, TensorId x, ops::Conv2dParams p) {
  if (const TensorEntry* e = weights.file().find(conv + ".weight"); e != nullptr && e->dtype == DType::kI8)
    return add_int8_conv(*this, conv, bn, x, p);
  Result<Tensor> w = weight(conv + ".weight");
  if (!w) return w.error();
  if (w->shape.rank != 4) return Error{conv + ".weight: not a convolution weight"};
  const int64_t cout = w->shape[0];
  Tensor bias{DType::kF32, Shape{cout}, nullptr, {}};
  const bool has_bias = weights.file().find(conv + ".bias") != nullptr;
  if (has_bias) {
    Result<Tensor> b = weight(conv + ".bias");
    if (!b) return b.error();
    if (!(b->shape == Shape{cout})) return Error{conv + ".bias: expected " + std::to_string(cout) + " values"};
    bias = *b;
  }
  Tensor wt = *w;
  if (!bn.empty()) {
    Result<BatchNorm> n = batch_norm(*this, bn, cout);
    if (!n) return n.error();
    float* wf = graph.weights(static_cast<size_t>(w->shape.elements()));
    float* bf = graph.weights(static_cast<size_t>(cout));
    std::span<const float> b0 = has_bias ? floats(bias) : std::span<const float>{};
    if (Status s = fold_batch_norm(floats(*w), b0, floats(n->gamma), floats(n->beta), floats(n->mean),
                                   floats(n->var), kBatchNormEps, {wf, static_cast<size_t>(w->shape.elements())},
                                   {bf, static_cast<size_t>(cout)});
        !s)
      return with_context(conv + " + " + bn, s.error());
    wt.data = wf;
    bias.data = bf;
  }
  const Shape in = graph.shape(x);
  if (in.rank != 4 || in[3] != wt.shape[3] * p.groups || cout % p.groups)
    return Error{conv + ".weight " + std::to_string(cout) + "x" + std::to_string(wt.shape[1]) + "x" +
                 std::to_string(wt.shape[2]) + "x" + std::to_string(wt.shape[3]) + " (groups " +
                 std::to_string(p.groups) + ") does not take the " + std::to_string(in[in.rank - 1]) +
                 " channels of " + graph.name(x)};
  Result<Shape> out_shape = ops::conv2d_output_shape(p, graph.shape(x), wt.shape);
  if (!out_shape) return with_context(conv, out_shape.error());
  const TensorId y = graph.tensor(conv, *out_shape);
  const bool biased = bias.data != nullptr;
  if (quantizable != nullptr) quantizable->push_back({conv, bn, false, x, y, graph.step_count(), p, wt, bias, -1, {}});
  add_backend_step(
      *this, conv, {x}, {y},
      [=](const ops::xnn::ThreadPool& pool, std::span<const Tensor> v) {
        return ops::xnn::conv2d_f32(pool, p, v[static_cast<size_t>(x)], wt, biased ? &bias : nullptr,
                                    v[static_cast<size_t>(y)]);
      },
      [=](std::span<const Tensor> v) {
        return ops::conv2d_ref(p, v[static_cast<size_t>(x)], wt, biased ? &bias : nullptr, v[static_cast<size_t>(y)]);
      });
  return y;
}

static Result<TensorId> add_linear(Layers& l, const std::string& fc, const std::string& bn, Tensor w, Tensor b,
                                   TensorId x) {
  Shape out = l.graph.shape(x);
  if (w.shape.rank != 2 || out[out.rank - 1] != w.shape[1])
    return Error{fc + ".weight: does not take " + std::to_string(out[out.rank - 1]) + " inputs"};
  if (!(b.shape == Shape{w.shape[0]})) return Error{fc + ".bias: expected " + std::to_string(w.shape[0]) + " values"};
  out[out.rank - 1] = w.shape[0];
  const TensorId y = l.graph.tensor(fc, out);
  if (l.quantizable != nullptr) l.quantizable->push_back({fc, bn, true, x, y, l.graph.step_count(), {}, w, b, -1, {}});
  add_backend_step(
      l, fc, {x}, {y},
      [=](const ops::xnn::ThreadPool& pool, std::span<const Tensor> v) {
        return ops::xnn::linear_f32(pool, v[static_cast<size_t>(x)], w, &b, v[static_cast<size_t>(y)]);
      },
      [=](std::span<const Tensor> v) {
        return ops::linear_ref(v[static_cast<size_t>(x)], w, &b, v[static_cast<size_t>(y)]);
      });
  return y;
}

Result<TensorId> Layers::linear(const std::string& fc, TensorId x) {
  if (const TensorEntry* e = weights.file().find(fc + ".weight"); e != nullptr && e->dtype == DType::kI8)
    return add_int8_linear(*this, fc, "", x);
  Result<Tensor> w = weight(fc + ".weight");
  if (!w) return w.error();
  Result<Tensor> b = weight(fc + ".bias");
  if (!b) return b.error();
  return add_linear(*this, fc, "", *w, *b, x);
}

Result<TensorId> Layers::linear_after_bn(const std::string& fc, const std::string& bn, int first, TensorId x) {
  if (const TensorEntry* e = weights.file().find(fc + ".weight"); e != nullptr && e->dtype == DType::kI8)
    return add_int8_linear(*this, fc, bn, x);
  Result<Tensor> w = weight(fc + ".weight");
  if (!w) return w.error();
  Result<Tensor> b = weight(fc + ".bias");
  if (!b) return b.error();
  if (w->shape.rank != 2 || !(b->shape == Shape{w->shape[0]}))
    return Error{fc + ": weight and bias shapes do not match"};
  const int64_t out = w->shape[0], in = w->shape[1], c = in - first;
  if (first < 0 || c <= 0) return Error{fc + ": no input columns from " + std::to_string(first)};
  Result<BatchNorm> n = batch_norm(*this, bn, c);
  if (!n) return n.error();
  float* wf = graph.weights(static_cast<size_t>(out * in));
  float* bf = graph.weights(static_cast<size_t>(out));
  const float *w0 = w->as<const float>(), *b0 = b->as<const float>();
  const float *g = n->gamma.as<const float>(), *be = n->beta.as<const float>();
  const float *mu = n->mean.as<const float>(), *var = n->var.as<const float>();
  for (int64_t o = 0; o < out; ++o) {
    double shift = b0[o];
    for (int64_t i = 0; i < in; ++i) {
      float wi = w0[o * in + i];
      if (i >= first) {
        const int64_t j = i - first;
        const float s = g[j] / std::sqrt(var[j] + kBatchNormEps);
        shift += static_cast<double>(wi) * (be[j] - mu[j] * s);
        wi *= s;
      }
      wf[o * in + i] = wi;
    }
    bf[o] = static_cast<float>(shift);
  }
  Tensor wt{DType::kF32, w->shape, wf, {}}, bt{DType::kF32, b->shape, bf, {}};
  return add_linear(*this, fc, bn, wt, bt, x);
}

Result<TensorId> Layers::layernorm(const std::string& norm, float eps, TensorId x) {
  Result<Tensor> g = weight(norm + ".weight");
  if (!g) return g.error();
  Result<Tensor> b = weight(norm + ".bias");
  if (!b) return b.error();
  const Shape s = graph.shape(x);
  if (!(g->shape == Shape{s[s.rank - 1]}) || !(b->shape == g->shape))
    return Error{norm + ": expected " + std::to_string(s[s.rank - 1]) + " channels"};
  const TensorId y = graph.tensor(norm, s);
  const Tensor gt = *g, bt = *b;
  const int64_t c = s[s.rank - 1];
  add_row_parallel_step(*this, norm, {x}, {y}, s.elements() / c,
                        [=](std::span<const Tensor> v, int64_t begin, int64_t end) {
                          return ops::layernorm(channel_rows(v[static_cast<size_t>(x)], c, begin, end), gt, bt, eps,
                                                channel_rows(v[static_cast<size_t>(y)], c, begin, end));
                        });
  return y;
}

static Result<TensorId> pool(Layers& l, const char* what, int k, TensorId x, bool max) {
  Shape s = l.graph.shape(x);
  if (s[1] % k || s[2] % k) return Error{l.graph.name(x) + ": " + what + " needs H and W divisible by " + std::to_string(k)};
  s[1] /= k;
  s[2] /= k;
  const TensorId y = l.graph.tensor(l.graph.name(x) + "." + what, s);
  const ops::Pool2dParams p{k, k};
  add_backend_step(
      l, what, {x}, {y},
      [=](const ops::xnn::ThreadPool& pool, std::span<const Tensor> v) {
        const Tensor &in = v[static_cast<size_t>(x)], &out = v[static_cast<size_t>(y)];
        return max ? ops::xnn::max_pool2d_f32(pool, p, in, out) : ops::xnn::avg_pool2d_f32(pool, p, in, out);
      },
      [=](std::span<const Tensor> v) {
        const Tensor &in = v[static_cast<size_t>(x)], &out = v[static_cast<size_t>(y)];
        return max ? ops::max_pool2d_ref(p, in, out) : ops::avg_pool2d_ref(p, in, out);
      });
  return y;
}

Result<TensorId> Layers::max_pool2(TensorId x) { return pool(*this, "max_pool", 2, x, true); }
Result<TensorId> Layers::avg_pool(int k, TensorId x) { return pool(*this, "avg_pool", k, x, false); }

Result<TensorId> Layers::upsample2(TensorId x) {
  Shape s = graph.shape(x);
  s[1] *= 2;
  s[2] *= 2;
  const TensorId y = graph.tensor(graph.name(x) + ".up", s);
  add_backend_step(
      *this, "upsample", {x}, {y},
      [=](const ops::xnn::ThreadPool& pool, std::span<const Tensor> v) {
        return ops::xnn::resize_bilinear2x_f32(pool, v[static_cast<size_t>(x)], v[static_cast<size_t>(y)]);
      },
      [=](std::span<const Tensor> v) {
        return ops::resize_bilinear2x_ref(v[static_cast<size_t>(x)], v[static_cast<size_t>(y)]);
      });
  return y;
}

Result<TensorId> Layers::roll(TensorId x, ops::RollAxis axis, int sign) {
  const TensorId y = graph.tensor(graph.name(x) + (axis == ops::RollAxis::kH ? ".roll_h" : ".roll_w"), graph.shape(x));
  const Shape s = graph.shape(x);
  add_row_parallel_step(*this, "channel_roll", {x}, {y}, s[0] * s[1],
                        [=](std::span<const Tensor> v, int64_t begin, int64_t end) {
                          return ops::channel_roll_rows(v[static_cast<size_t>(x)], axis, sign,
                                                        v[static_cast<size_t>(y)], begin, end);
                        });
  return y;
}

Result<TensorId> Layers::concat(TensorId a, TensorId b) {
  Shape s = graph.shape(a);
  const Shape sb = graph.shape(b);
  if (s.rank != sb.rank) return Error{"concat " + graph.name(a) + ", " + graph.name(b) + ": ranks differ"};
  s[s.rank - 1] += sb[sb.rank - 1];
  const TensorId y = graph.tensor("cat(" + graph.name(a) + ", " + graph.name(b) + ")", s);
  add_backend_step(
      *this, "concat", {a, b}, {y},
      [=](const ops::xnn::ThreadPool& pool, std::span<const Tensor> v) {
        return ops::xnn::concat_channels_f32(pool, v[static_cast<size_t>(a)], v[static_cast<size_t>(b)],
                                             v[static_cast<size_t>(y)]);
      },
      [=](std::span<const Tensor> v) {
        return ops::concat_channels_ref(v[static_cast<size_t>(a)], v[static_cast<size_t>(b)],
                                        v[static_cast<size_t>(y)]);
      });
  return y;
}

void Layers::add_into(TensorId a, TensorId b) {
  add_backend_step(
      *this, "add", {a, b}, {a},
      [=](const ops::xnn::ThreadPool& pool, std::span<const Tensor> v) {
        return ops::xnn::add_f32(pool, v[static_cast<size_t>(a)], v[static_cast<size_t>(b)], v[static_cast<size_t>(a)]);
      },
      [=](std::span<const Tensor> v) {
        return ops::add_ref(v[static_cast<size_t>(a)], v[static_cast<size_t>(b)], v[static_cast<size_t>(a)]);
      });
}

void Layers::gelu(TensorId a) {
  const Shape s = graph.shape(a);
  const int64_t c = s[s.rank - 1];
  add_row_parallel_step(*this, "gelu", {a}, {a}, s.elements() / c,
                        [=](std::span<const Tensor> v, int64_t begin, int64_t end) {
                          const Tensor rows = channel_rows(v[static_cast<size_t>(a)], c, begin, end);
                          return ops::gelu(rows, rows);
                        });
}

void Layers::normalize(TensorId x, const float* mean, const float* std, int channels) {
  float* scale = graph.weights(static_cast<size_t>(channels));
  float* shift = graph.weights(static_cast<size_t>(channels));
  for (int c = 0; c < channels; ++c) {
    scale[c] = 1.0f / std[c];
    shift[c] = -mean[c] / std[c];
  }
  const Tensor st{DType::kF32, Shape{channels}, scale, {}}, sh{DType::kF32, Shape{channels}, shift, {}};
  graph.step("normalize", {x}, {x}, [=](std::span<const Tensor> v) {
    const Tensor& t = v[static_cast<size_t>(x)];
    if (Status s = ops::multiply_ref(t, st, t); !s) return s;
    return ops::add_ref(t, sh, t);
  });
}

std::vector<std::string> conv_weight_names(const ModelFile& file, std::span<const std::string_view> prefixes) {
  std::vector<std::string> out;
  for (const TensorEntry& e : file.entries()) {
    if (!e.name.ends_with(".weight") || e.shape.rank != 4) continue;
    for (std::string_view p : prefixes)
      if (e.name.starts_with(p)) {
        out.push_back(e.name);
        break;
      }
  }
  return out;
}

}  // namespace dfgap::engine::graph
