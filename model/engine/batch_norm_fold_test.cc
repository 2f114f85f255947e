#include "model/engine/batch_norm_fold.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace dfgap::engine {
namespace {

// A plain NHWC x OHWI convolution (stride 1, no padding) for the check below.
std::vector<float> conv(const std::vector<float>& x, int H, int W, int I, const std::vector<float>& w, int O, int K,
                        const std::vector<float>& b) {
  const int OH = H - K + 1, OW = W - K + 1;
  std::vector<float> y(static_cast<size_t>(OH * OW * O));
  for (int oy = 0; oy < OH; ++oy)
    for (int ox = 0; ox < OW; ++ox)
      for (int o = 0; o < O; ++o) {
        double acc = b.empty() ? 0.0 : b[static_cast<size_t>(o)];
        for (int ky = 0; ky < K; ++ky)
          for (int kx = 0; kx < K; ++kx)
            for (int i = 0; i < I; ++i)
              acc += static_cast<double>(x[static_cast<size_t>(((oy + ky) * W + ox + kx) * I + i)]) *
                     w[static_cast<size_t>(((o * K + ky) * K + kx) * I + i)];
        y[static_cast<size_t>((oy * OW + ox) * O + o)] = static_cast<float>(acc);
      }
  return y;
}

TEST(FoldBatchNorm, ConvThenBatchNormEqualsTheFoldedConv) {
  std::mt19937 rng(42);
  std::normal_distribution<float> normal;
  std::uniform_real_distribution<float> positive(0.1f, 3.0f);
  for (int trial = 0; trial < 20; ++trial) {
    const int H = 6, W = 5, I = 3 + trial % 3, O = 2 + trial % 4, K = 1 + trial % 3;
    const bool with_bias = trial % 2 == 0;
    std::vector<float> x(static_cast<size_t>(H * W * I)), w(static_cast<size_t>(O * K * K * I));
    std::vector<float> b, gamma(O), beta(O), mean(O), var(O);
    for (float& v : x) v = normal(rng);
    for (float& v : w) v = normal(rng);
    if (with_bias) b.resize(static_cast<size_t>(O));
    for (float& v : b) v = normal(rng);
    for (int o = 0; o < O; ++o) {
      gamma[o] = normal(rng), beta[o] = normal(rng), mean[o] = normal(rng), var[o] = positive(rng);
    }
    const float eps = 1e-5f;
    std::vector<float> y = conv(x, H, W, I, w, O, K, b);
    for (size_t k = 0; k < y.size(); ++k) {  // PyTorch's eval-mode BatchNorm2d over channels-last
      const size_t o = k % static_cast<size_t>(O);
      y[k] = (y[k] - mean[o]) / std::sqrt(var[o] + eps) * gamma[o] + beta[o];
    }
    std::vector<float> wf(w.size()), bf(static_cast<size_t>(O));
    ASSERT_TRUE(fold_batch_norm(w, b, gamma, beta, mean, var, eps, wf, bf));
    const std::vector<float> folded = conv(x, H, W, I, wf, O, K, bf);
    for (size_t k = 0; k < y.size(); ++k) EXPECT_NEAR(folded[k], y[k], 1e-4f * (1 + std::fabs(y[k]))) << trial;
  }
}

TEST(FoldBatchNorm, InPlaceAndRefusals) {
  std::vector<float> w{1, 2, 3, 4}, b{1, -1};
  const std::vector<float> gamma{2, 1}, beta{0, 1}, mean{1, 0}, var{3, 0};
  ASSERT_TRUE(fold_batch_norm(w, b, gamma, beta, mean, var, 1.0f, w, b));
  EXPECT_FLOAT_EQ(w[0], 1.0f);  // s0 = 2 / sqrt(4) = 1
  EXPECT_FLOAT_EQ(w[3], 4.0f);  // s1 = 1 / sqrt(1) = 1
  EXPECT_FLOAT_EQ(b[0], 0.0f);  // (1 - 1) * 1 + 0
  EXPECT_FLOAT_EQ(b[1], 0.0f);  // (-1 - 0) * 1 + 1
  std::vector<float> out(4), bout(2);
  const std::vector<float> three{1, 1, 1};
  EXPECT_FALSE(fold_batch_norm(w, {}, three, beta, mean, var, 1e-5f, out, bout));
  const std::vector<float> negative{-1, -1};
  EXPECT_FALSE(fold_batch_norm(w, {}, gamma, beta, mean, negative, 0.5f, out, bout));
  std::vector<float> odd(3);
  EXPECT_FALSE(fold_batch_norm(odd, {}, gamma, beta, mean, var, 1e-5f, odd, bout));
}

}  // namespace
}  // namespace dfgap::engine
