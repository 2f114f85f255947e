#include "model/engine/graph/mixture.h"

#include "model/engine/detect/mixture_map.h"
#include "model/engine/graph/backend.h"

namespace dfgap::engine::graph {
namespace {

ops::Conv2dParams conv_params(int k, bool relu) {
  ops::Conv2dParams p;
  p.pad_top = p.pad_bottom = p.pad_left = p.pad_right = k / 2;
  p.relu = relu;
  return p;
}

}  // namespace

Result<MixtureOutputs> add_mixture(Layers& l, const std::string& m, TensorId x) {
  const Shape s = l.graph.shape(x);
  if (s.rank != 4 || s[0] != 1 || s[1] != s[2]) return Error{m + ": needs a square [1, h, w, C] input"};
  const int h = static_cast<int>(s[1]), w = static_cast<int>(s[2]), c = static_cast<int>(s[3]);
  // cat([feats, coordinate_grid]) along channels: the grid is rewritten each frame, since the
  // arena reuses the buffer.
  const TensorId coords = l.graph.tensor(m + ".coordinates", Shape{1, h, w, c + 2});
  l.graph.step(m + ".coordinates", {x}, {coords}, [=](std::span<const Tensor> v) {
    const float* in = v[static_cast<size_t>(x)].as<const float>();
    float* out = v[static_cast<size_t>(coords)].as<float>();
    for (int64_t i = 0; i < int64_t{h} * w; ++i)
      for (int ch = 0; ch < c; ++ch) out[i * (c + 2) + ch] = in[i * c + ch];
    detect::coordinate_grid(h, w, c + 2, c, out);
    return Status::Ok();
  });
  Result<TensorId> e = l.conv(m + ".encode.0", "", coords, conv_params(3, true));
  if (!e) return e.error();
  Result<TensorId> pooled = l.avg_pool(h, *e);
  if (!pooled) return pooled.error();
  Result<TensorId> raw_mu = l.linear(m + ".mu", *pooled);
  if (!raw_mu) return raw_mu.error();
  Result<TensorId> raw_sigma2 = l.linear(m + ".sigma2", *pooled);
  if (!raw_sigma2) return raw_sigma2.error();
  Result<TensorId> raw_rho = l.linear(m + ".rho", *pooled);
  if (!raw_rho) return raw_rho.error();
  const int64_t k = l.graph.shape(*raw_rho)[3];
  if (k < 1 || k > detect::kMaxMixtureComponents)
    return Error{m + ": " + std::to_string(k) + " components, not 1.." + std::to_string(detect::kMaxMixtureComponents)};
  if (l.graph.shape(*raw_mu)[3] != 2 * k || l.graph.shape(*raw_sigma2)[3] != 2 * k)
    return Error{m + ": mu and sigma2 must have 2 K outputs for K = " + std::to_string(k) + " components"};
  MixtureOutputs out{};
  out.mu = l.graph.tensor(m + ".mu", Shape{k, 2});
  out.sigma = l.graph.tensor(m + ".sigma", Shape{k, 2});
  out.rho = l.graph.tensor(m + ".rho", Shape{k});
  const TensorId rm = *raw_mu, rs = *raw_sigma2, rr = *raw_rho, mu = out.mu, sg = out.sigma, rh = out.rho;
  l.graph.step(m + ".components", {rm, rs, rr}, {mu, sg, rh}, [=](std::span<const Tensor> v) {
    auto data = [&](TensorId id) { return at(v, id).as<float>(); };
    detect::mixture_components(data(rm), data(rs), data(rr), static_cast<int>(k), kMixtureRhoMax, data(mu), data(sg),
                               data(rh));
    return Status::Ok();
  });
  Result<TensorId> pi = l.conv(m + ".pi", "", *e, conv_params(1, false));
  if (!pi) return pi.error();
  Result<TensorId> bg = l.conv(m + ".bg", "", *e, conv_params(1, false));
  if (!bg) return bg.error();
  if (l.graph.shape(*pi)[3] != k || l.graph.shape(*bg)[3] != 1)
    return Error{m + ": pi must have K = " + std::to_string(k) + " outputs and bg one"};
  out.pi_logits = *pi;
  out.map = l.graph.tensor(m + ".map", Shape{1, h, w, k + 1});
  const TensorId pl = *pi, bl = *bg, map = out.map;
  // Every pixel on its own: split by rows across the pool's threads (3.6 ms on one thread, edge).
  add_row_parallel_step(l, m + ".map", {mu, sg, rh, pl, bl}, {map}, h,
                        [=](std::span<const Tensor> v, int64_t begin, int64_t end) {
                          auto in = [&](TensorId id) { return at(v, id).as<const float>(); };
                          detect::mixture_density_rows(in(mu), in(sg), in(rh), static_cast<int>(k), in(pl), in(bl),
                                                       h, w, static_cast<int>(begin), static_cast<int>(end),
                                                       at(v, map).as<float>());
                          return Status::Ok();
                        });
  Result<TensorId> f = l.conv(m + ".fuse.0", "", map, conv_params(3, true));
  if (!f) return f.error();
  out.features = *f;
  return out;
}

}  // namespace dfgap::engine::graph
