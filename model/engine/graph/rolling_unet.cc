#include "model/engine/graph/rolling_unet.h"

namespace dfgap::engine::graph {
namespace {

using ops::RollAxis;

// Result<TensorId> through early returns without a macro per line.
#define DFGAP_TRY(var, expr)              \
  Result<TensorId> var##_r = (expr);      \
  if (!var##_r) return var##_r.error();   \
  const TensorId var = *var##_r

ops::Conv2dParams same3x3(bool relu) {
  ops::Conv2dParams p;
  p.pad_top = p.pad_bottom = p.pad_left = p.pad_right = 1;
  p.relu = relu;
  return p;
}

// nn.Sequential(Conv2d, BatchNorm2d, ReLU, Conv2d, BatchNorm2d, ReLU).
Result<TensorId> double_conv(Layers& l, const std::string& m, TensorId x) {
  DFGAP_TRY(a, l.conv(m + ".0", m + ".1", x, same3x3(true)));
  return l.conv(m + ".3", m + ".4", a, same3x3(true));
}

// 3x3 conv, GELU, LayerNorm over channels.
Result<TensorId> feature_incentive(Layers& l, const std::string& m, float eps, TensorId x) {
  DFGAP_TRY(y, l.conv(m + ".proj", "", x, same3x3(false)));
  l.gelu(y);
  return l.layernorm(m + ".norm", eps, y);
}

Result<TensorId> lo2(Layers& l, const std::string& m, float eps, TensorId x) {
  const int c = static_cast<int>(l.graph.shape(x)[3]);
  // Branch 1: roll along H, fc_h1, GELU, roll along W, fc_w1, + x.
  DFGAP_TRY(r1, l.roll(x, RollAxis::kH, 1));
  DFGAP_TRY(h1, l.linear(m + ".fc_h1", r1));
  l.gelu(h1);
  DFGAP_TRY(r2, l.roll(h1, RollAxis::kW, 1));
  DFGAP_TRY(b1, l.linear(m + ".fc_w1", r2));
  l.add_into(b1, x);
  // Branch 2: roll along W backwards, fc_w2, GELU, roll along H, fc_h2, + x.
  DFGAP_TRY(r3, l.roll(x, RollAxis::kW, -1));
  DFGAP_TRY(w2, l.linear(m + ".fc_w2", r3));
  l.gelu(w2);
  DFGAP_TRY(r4, l.roll(w2, RollAxis::kH, 1));
  DFGAP_TRY(b2, l.linear(m + ".fc_h2", r4));
  l.add_into(b2, x);
  DFGAP_TRY(cat, l.concat(b1, b2));
  DFGAP_TRY(normed, l.layernorm(m + ".norm", eps, cat));
  DFGAP_TRY(mlp, l.linear(m + ".fuse_mlp", normed));
  l.add_into(mlp, x);
  ops::Conv2dParams dw = same3x3(false);
  dw.groups = c;
  DFGAP_TRY(d, l.conv(m + ".dw", "", x, dw));
  ops::Conv2dParams pw;
  pw.relu = true;
  DFGAP_TRY(p, l.conv(m + ".pw", "", d, pw));
  DFGAP_TRY(both, l.concat(mlp, p));
  return l.linear_after_bn(m + ".out", m + ".bn", c, both);
}


}  // namespace

Result<RollingUNetOutputs> add_rolling_unet(Layers& l, const std::string& prefix, float eps, TensorId x) {
  const Shape s = l.graph.shape(x);
  if (s.rank != 4 || s[0] != 1 || s[1] % 16 || s[2] % 16)
    return Error{prefix + ": needs a [1, H, W, C] input with H and W divisible by 16"};
  const std::string m = prefix + ".";
  DFGAP_TRY(t1, double_conv(l, m + "conv1", x));
  DFGAP_TRY(q1, l.max_pool2(t1));
  DFGAP_TRY(t2, double_conv(l, m + "conv2", q1));
  DFGAP_TRY(q2, l.max_pool2(t2));
  DFGAP_TRY(t3, double_conv(l, m + "conv3", q2));
  DFGAP_TRY(q3, l.max_pool2(t3));
  DFGAP_TRY(f1, feature_incentive(l, m + "fib1", eps, q3));
  DFGAP_TRY(e1, lo2(l, m + "lo2_enc", eps, f1));
  DFGAP_TRY(t4, l.layernorm(m + "norm1", eps, e1));
  DFGAP_TRY(q4, l.max_pool2(t4));
  DFGAP_TRY(f2, feature_incentive(l, m + "fib2", eps, q4));
  DFGAP_TRY(e2, lo2(l, m + "lo2_mid", eps, f2));
  DFGAP_TRY(mid, l.layernorm(m + "norm2", eps, e2));
  DFGAP_TRY(f3, feature_incentive(l, m + "fib3", eps, mid));
  DFGAP_TRY(u4, l.upsample2(f3));
  l.add_into(u4, t4);
  DFGAP_TRY(e3, lo2(l, m + "lo2_dec", eps, u4));
  DFGAP_TRY(d4, l.layernorm(m + "norm3", eps, e3));
  DFGAP_TRY(r4, l.conv(m + "reduce4.0", m + "reduce4.1", d4, same3x3(true)));
  DFGAP_TRY(d3, l.upsample2(r4));
  l.add_into(d3, t3);
  DFGAP_TRY(c3, double_conv(l, m + "dec3", d3));
  DFGAP_TRY(d2, l.upsample2(c3));
  l.add_into(d2, t2);
  DFGAP_TRY(c2, double_conv(l, m + "dec2", d2));
  DFGAP_TRY(d1, l.upsample2(c2));
  l.add_into(d1, t1);
  DFGAP_TRY(global, double_conv(l, m + "dec1", d1));
  return RollingUNetOutputs{global, d3, d4};
}

#undef DFGAP_TRY

}  // namespace dfgap::engine::graph
