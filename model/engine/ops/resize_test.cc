#include "model/engine/ops/resize.h"

#include <gtest/gtest.h>

#include "model/engine/ops/test_util.h"

namespace dfgap::engine::ops {
namespace {

using testing::Owned;

// rolling_unet._up (F.interpolate x2, bilinear, align_corners=False) on odd and even sizes.
TEST(ResizeRef, MatchesRollingUnetUpsampling) {
  const auto& f = testing::TorchFixtures::get();
  Owned<float> x = f.tensor("up/x"), want = f.tensor("up/y"), y(want.t.shape);
  ASSERT_TRUE(resize_bilinear2x_ref(x.t, y.t).ok());
  EXPECT_TRUE(testing::all_close(y.data, want.data, 1e-6, 1e-6));
}

TEST(ResizeRef, RefusesAnOutputThatIsNotTwiceTheInput) {
  Owned<float> x(Shape{1, 3, 3, 2}), y(Shape{1, 6, 5, 2});
  EXPECT_FALSE(resize_bilinear2x_ref(x.t, y.t).ok());
}

}  // namespace
}  // namespace dfgap::engine::ops
