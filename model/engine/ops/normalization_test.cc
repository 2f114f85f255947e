#include "model/engine/ops/normalization.h"

#include <gtest/gtest.h>

#include "model/engine/batch_norm_fold.h"
#include "model/engine/ops/conv2d.h"
#include "model/engine/ops/test_util.h"

namespace dfgap::engine::ops {
namespace {

using testing::Owned;

using LayerNormKernel = Status (*)(const Tensor&, const Tensor&, const Tensor&, float, const Tensor&);

// torch.nn.LayerNorm's outputs in the fixtures, at both epsilons the model uses.
void expect_matches_torch(LayerNormKernel kernel) {
  const auto& f = testing::TorchFixtures::get();
  for (const char* key : {"layernorm_1e-06", "layernorm_0.001"}) {
    const std::string k = key;
    Owned<float> x = f.tensor(k + "/x"), g = f.tensor(k + "/gamma"), b = f.tensor(k + "/beta");
    Owned<float> want = f.tensor(k + "/y"), y(want.t.shape);
    const float eps = k == "layernorm_1e-06" ? 1e-6f : 1e-3f;
    ASSERT_TRUE(kernel(x.t, g.t, b.t, eps, y.t).ok());
    EXPECT_TRUE(testing::all_close(y.data, want.data, 1e-5, 1e-5)) << key;
  }
}

TEST(LayerNormRef, MatchesTorchAtBothEpsilons) { expect_matches_torch(layernorm_ref); }

// torch's fixtures, and random rows at the backbone's and the ViT's widths (offset, so the mean
// is far from 0 as in the residual stream) and odd ones.
TEST(LayerNorm, MatchesTheReference) {
  expect_matches_torch(layernorm);
  std::mt19937 rng(5);
  for (int64_t c : {int64_t{1}, int64_t{3}, int64_t{64}, int64_t{192}, int64_t{257}}) {
    Owned<float> x(Shape{5, 7, c}), g(Shape{c}), b(Shape{c}), want(x.t.shape), got(x.t.shape);
    testing::fill_uniform(x, rng, 2.0, 6.0);
    testing::fill_uniform(g, rng, -2.0, 2.0);
    testing::fill_uniform(b, rng, -1.0, 1.0);
    ASSERT_TRUE(layernorm_ref(x.t, g.t, b.t, 1e-6f, want.t).ok());
    ASSERT_TRUE(layernorm(x.t, g.t, b.t, 1e-6f, got.t).ok());
    EXPECT_TRUE(testing::all_close(got.data, want.data, 1e-4, 1e-5)) << c << " channels";
  }
  Owned<float> x(Shape{2, 4}), g(Shape{3}), b(Shape{4}), y(Shape{2, 4});
  EXPECT_FALSE(layernorm(x.t, g.t, b.t, 1e-6f, y.t).ok());
}

struct ConvBn {
  Owned<float> x, w, b, mean, var, gamma, beta, want;
  ConvBn()
      : x(get("x")), w(get("w")), b(get("b")), mean(get("running_mean")), var(get("running_var")),
        gamma(get("weight")), beta(get("bias")), want(get("y")) {}
  static Owned<float> get(const std::string& k) { return testing::TorchFixtures::get().tensor("conv_bn/" + k); }
  BatchNormParams bn() const { return {&mean.t, &var.t, &gamma.t, &beta.t, 1e-5f}; }
};

Conv2dParams same3x3() {
  Conv2dParams p;
  p.pad_top = p.pad_bottom = p.pad_left = p.pad_right = 1;
  return p;
}

TEST(BatchNormRef, AfterConvMatchesTorchEval) {
  ConvBn c;
  Owned<float> conv(c.want.t.shape), y(c.want.t.shape);
  ASSERT_TRUE(conv2d_ref(same3x3(), c.x.t, c.w.t, &c.b.t, conv.t).ok());
  ASSERT_TRUE(batchnorm_ref(c.bn(), conv.t, y.t).ok());
  EXPECT_TRUE(testing::all_close(y.data, c.want.data, 1e-5, 1e-5));
}

// The fold the graph does at load (model/engine/batch_norm_fold.h), against torch's conv + BN.
TEST(BatchNormRef, LoadTimeFoldMatchesTorchEval) {
  ConvBn c;
  Owned<float> w(c.w.t.shape), b(c.b.t.shape);
  ASSERT_TRUE(fold_batch_norm(c.w.data, c.b.data, c.gamma.data, c.beta.data, c.mean.data, c.var.data, 1e-5f,
                              w.data, b.data)
                  .ok());
  Owned<float> y(c.want.t.shape);
  ASSERT_TRUE(conv2d_ref(same3x3(), c.x.t, w.t, &b.t, y.t).ok());
  EXPECT_TRUE(testing::all_close(y.data, c.want.data, 1e-5, 1e-5));
}

}  // namespace
}  // namespace dfgap::engine::ops
