#include "model/engine/ops/linear.h"

#include <gtest/gtest.h>

#include "model/engine/ops/test_util.h"

namespace dfgap::engine::ops {
namespace {

using testing::Owned;

TEST(LinearRef, MatchesTorchWithTorchWeightLayout) {
  const auto& f = testing::TorchFixtures::get();
  Owned<float> x = f.tensor("linear/x"), w = f.tensor("linear/w"), b = f.tensor("linear/b");
  Owned<float> want = f.tensor("linear/y"), y(want.t.shape);
  ASSERT_TRUE(linear_ref(x.t, w.t, &b.t, y.t).ok());
  EXPECT_TRUE(testing::all_close(y.data, want.data, 1e-5, 1e-6));
}

TEST(LinearRef, FusedReluAndShapeErrors) {
  Owned<float> x(Shape{2, 2}), w(Shape{1, 2}), y(Shape{2, 1});
  x.data = {1.0f, 2.0f, -3.0f, 1.0f};
  x.t.data = x.p();
  w.data = {1.0f, 1.0f};
  w.t.data = w.p();
  ASSERT_TRUE(linear_ref(x.t, w.t, nullptr, y.t, true).ok());
  EXPECT_EQ(y.data, (std::vector<float>{3.0f, 0.0f}));
  Owned<float> bad(Shape{2, 2});
  Status s = linear_ref(x.t, w.t, nullptr, bad.t);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("linear output"), std::string::npos) << s.error().message;
}

}  // namespace
}  // namespace dfgap::engine::ops
