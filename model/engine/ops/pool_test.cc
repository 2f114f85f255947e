#include "model/engine/ops/pool.h"

#include <gtest/gtest.h>

#include "model/engine/ops/test_util.h"

namespace dfgap::engine::ops {
namespace {

using testing::Owned;

TEST(PoolRef, MaxAndAverageMatchTorchOnOddSizes) {
  const auto& f = testing::TorchFixtures::get();
  Owned<float> x = f.tensor("pool/x");
  Owned<float> want_max = f.tensor("pool/max2"), want_avg = f.tensor("pool/avg3s2");
  Owned<float> y_max(want_max.t.shape), y_avg(want_avg.t.shape);
  ASSERT_TRUE(max_pool2d_ref({2, 2}, x.t, y_max.t).ok());
  EXPECT_EQ(y_max.data, want_max.data);
  ASSERT_TRUE(avg_pool2d_ref({3, 2}, x.t, y_avg.t).ok());
  EXPECT_TRUE(testing::all_close(y_avg.data, want_avg.data, 1e-6, 1e-6));
}

TEST(PoolRef, RefusesAWindowLargerThanTheInput) {
  Owned<float> x(Shape{1, 1, 3, 1}), y(Shape{1, 1, 1, 1});
  EXPECT_FALSE(max_pool2d_ref({2, 2}, x.t, y.t).ok());
}

}  // namespace
}  // namespace dfgap::engine::ops
