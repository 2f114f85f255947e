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
  EXPECT_FALSE(channel_roll(x.t, RollAxis::kH, 1, x.t).ok());
}

// Bit-exact (a copy): batches, more channels than positions (shifts wrap several times), shifts
// larger than the axis, both signs and axes.
TEST(ChannelRoll, MatchesTheReference) {
  std::mt19937 rng(3);
  for (const Shape& s : {Shape{2, 4, 5, 11}, Shape{1, 8, 8, 64}, Shape{1, 1, 3, 7}, Shape{1, 6, 2, 1}})
    for (RollAxis axis : {RollAxis::kH, RollAxis::kW})
      for (int sign : {1, -1, 3, -7, 0}) {
        Owned<float> x(s), want(s), got(s);
        testing::fill_uniform(x, rng, -1.0, 1.0);
        ASSERT_TRUE(channel_roll_ref(x.t, axis, sign, want.t).ok());
        ASSERT_TRUE(channel_roll(x.t, axis, sign, got.t).ok());
        EXPECT_EQ(got.data, want.data) << s[1] << "x" << s[2] << "x" << s[3] << " axis "
                                       << (axis == RollAxis::kH ? "H" : "W") << " sign " << sign;
      }
}

}  // namespace
}  // namespace dfgap::engine::ops
