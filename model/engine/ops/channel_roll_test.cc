#include "model/engine/ops/channel_roll.h"

#include <gtest/gtest.h>

#include "model/engine/ops/test_util.h"

namespace dfgap::engine::ops {
namespace {

using testing::Owned;

// rolling_unet.channel_roll itself, on 11 channels over H = 4 and W = 5 (shifts wrap twice).
TEST(ChannelRollRef, BitExactWithRollingUnet) {
  const auto& f = testing::TorchFixtures::get();
  Owned<float> x = f.tensor("roll/x"), y(x.t.shape);
  struct Case {
    const char* key;
    RollAxis axis;
    int sign;
  };
  for (const Case& c : {Case{"roll/h+", RollAxis::kH, 1}, Case{"roll/h-", RollAxis::kH, -1},
                        Case{"roll/w+", RollAxis::kW, 1}, Case{"roll/w-", RollAxis::kW, -1}}) {
    ASSERT_TRUE(channel_roll_ref(x.t, c.axis, c.sign, y.t).ok());
    EXPECT_EQ(y.data, f.tensor(c.key).data) << c.key;
  }
}

TEST(ChannelRollRef, RefusesInPlace) {
  Owned<float> x(Shape{1, 2, 2, 3});
  EXPECT_FALSE(channel_roll_ref(x.t, RollAxis::kH, 1, x.t).ok());
}

}  // namespace
}  // namespace dfgap::engine::ops
