#include "model/engine/ops/xnnpack/pool.h"

#include <gtest/gtest.h>

#include "model/engine/ops/test_util.h"
#include "model/engine/ops/xnnpack/test_pools.h"

namespace dfgap::engine::ops::xnn {
namespace {

using ops::testing::Owned;

TEST(XnnPool, MaxAndAverageMatchReferenceOnOddSizes) {
  std::mt19937 rng(61);
  for (const Shape& s : {Shape{1, 8, 8, 16}, Shape{2, 7, 9, 3}, Shape{1, 5, 5, 1}}) {
    for (const Pool2dParams p : {Pool2dParams{2, 2}, Pool2dParams{3, 2}, Pool2dParams{3, 1}}) {
      Owned<float> x(s);
      ops::testing::fill_uniform(x, rng, -4, 4);
      const Shape out{s[0], (s[1] - p.kernel) / p.stride + 1, (s[2] - p.kernel) / p.stride + 1, s[3]};
      Owned<float> want_max(out), want_avg(out), y_max(out), y_avg(out);
      ASSERT_TRUE(max_pool2d_ref(p, x.t, want_max.t).ok());
      ASSERT_TRUE(avg_pool2d_ref(p, x.t, want_avg.t).ok());
      for (size_t threads : {1u, 2u}) {
        Result<Operator> mx = max_pool2d_f32(testing_pool(threads), p, x.t, y_max.t);
        Result<Operator> av = avg_pool2d_f32(testing_pool(threads), p, x.t, y_avg.t);
        ASSERT_TRUE(mx.ok()) << mx.error().message;
        ASSERT_TRUE(av.ok()) << av.error().message;
        ASSERT_TRUE(mx->run().ok() && av->run().ok());
        EXPECT_EQ(y_max.data, want_max.data);
        EXPECT_TRUE(ops::testing::all_close(y_avg.data, want_avg.data, 1e-6, 1e-6));
      }
    }
  }
}

}  // namespace
}  // namespace dfgap::engine::ops::xnn
