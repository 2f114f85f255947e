#include "model/engine/ops/activation.h"

#include <gtest/gtest.h>

#include "model/engine/ops/test_util.h"

namespace dfgap::engine::ops {
namespace {

using testing::Owned;

TEST(ActivationRef, GeluSigmoidExpMatchTorch) {
  const auto& f = testing::TorchFixtures::get();
  Owned<float> x = f.tensor("unary/x"), y(x.t.shape);
  ASSERT_TRUE(gelu_ref(x.t, y.t).ok());
  EXPECT_TRUE(testing::all_close(y.data, f.tensor("unary/gelu").data, 1e-6, 1e-6));
  ASSERT_TRUE(sigmoid_ref(x.t, y.t).ok());
  EXPECT_TRUE(testing::all_close(y.data, f.tensor("unary/sigmoid").data, 1e-6, 1e-7));
  Owned<float> half = x;
  for (float& v : half.data) v *= 0.5f;
  ASSERT_TRUE(exp_ref(half.t, y.t).ok());
  EXPECT_TRUE(testing::all_close(y.data, f.tensor("unary/exp").data, 1e-6, 0.0));
}

// Over GELU's whole working range and beyond Eigen's clamp at |x / sqrt(2)| = 4, in place too.
// Where 1 + erf cancels (x below about -4, GELU near 0) the error is absolute, about 1e-6.
TEST(Activation, GeluMatchesTheReference) {
  std::mt19937 rng(7);
  Owned<float> x(Shape{3, 1001}), want(x.t.shape), got(x.t.shape);
  testing::fill_uniform(x, rng, -12.0, 12.0);
  x.data[0] = 0.0f;
  x.data[1] = -0.0f;
  x.data[2] = 1e-30f;
  ASSERT_TRUE(gelu_ref(x.t, want.t).ok());
  ASSERT_TRUE(gelu(x.t, got.t).ok());
  EXPECT_TRUE(testing::all_close(got.data, want.data, 2e-6, 2e-6));
  ASSERT_TRUE(gelu(x.t, x.t).ok());
  EXPECT_EQ(x.data, got.data);
  Owned<float> other(Shape{3, 1000});
  EXPECT_FALSE(gelu(x.t, other.t).ok());
}

TEST(ActivationRef, SoftmaxMatchesTorchOnLargeLogits) {
  const auto& f = testing::TorchFixtures::get();
  Owned<float> x = f.tensor("softmax/x"), y(x.t.shape);
  ASSERT_TRUE(softmax_ref(x.t, y.t).ok());
  EXPECT_TRUE(testing::all_close(y.data, f.tensor("softmax/y").data, 1e-5, 1e-7));
}

TEST(ActivationRef, ReluInPlace) {
  Owned<float> x(Shape{4});
  x.data = {-1.0f, 0.0f, 2.5f, -0.0f};
  ASSERT_TRUE(relu_ref(x.t, x.t).ok());
  EXPECT_EQ(x.data, (std::vector<float>{0.0f, 0.0f, 2.5f, 0.0f}));
}

}  // namespace
}  // namespace dfgap::engine::ops
