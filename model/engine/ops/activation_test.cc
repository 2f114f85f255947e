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
