#include "model/engine/ops/xnnpack/elementwise.h"

#include <gtest/gtest.h>

#include "model/engine/ops/test_util.h"
#include "model/engine/ops/xnnpack/test_pools.h"

namespace dfgap::engine::ops::xnn {
namespace {

using ops::testing::Owned;

TEST(XnnElementwise, AddAndMultiplyMatchReferenceIncludingPerChannel) {
  std::mt19937 rng(51);
  const Shape a_shape{2, 5, 3, 7};
  for (const Shape& b_shape : {a_shape, Shape{7}}) {
    Owned<float> a(a_shape), b(b_shape), want(a_shape), y(a_shape);
    ops::testing::fill_uniform(a, rng, -3, 3);
    ops::testing::fill_uniform(b, rng, -3, 3);
    for (size_t threads : {1u, 2u}) {
      ASSERT_TRUE(add_ref(a.t, b.t, want.t).ok());
      Result<Operator> op = add_f32(testing_pool(threads), a.t, b.t, y.t);
      ASSERT_TRUE(op.ok()) << op.error().message;
      ASSERT_TRUE(op->run().ok());
      EXPECT_TRUE(ops::testing::all_close(y.data, want.data, 0, 0));
      ASSERT_TRUE(multiply_ref(a.t, b.t, want.t).ok());
      op = multiply_f32(testing_pool(threads), a.t, b.t, y.t);
      ASSERT_TRUE(op.ok()) << op.error().message;
      ASSERT_TRUE(op->run().ok());
      EXPECT_TRUE(ops::testing::all_close(y.data, want.data, 0, 0));
    }
  }
}

TEST(XnnElementwise, ConcatChannelsMatchesReference) {
  std::mt19937 rng(52);
  Owned<float> a(Shape{1, 5, 3, 13}), b(Shape{1, 5, 3, 6}), want(Shape{1, 5, 3, 19}), y(Shape{1, 5, 3, 19});
  ops::testing::fill_uniform(a, rng, -1, 1);
  ops::testing::fill_uniform(b, rng, -1, 1);
  ASSERT_TRUE(concat_channels_ref(a.t, b.t, want.t).ok());
  for (size_t threads : {1u, 2u}) {
    std::fill(y.data.begin(), y.data.end(), -5.0f);
    Result<Operator> op = concat_channels_f32(testing_pool(threads), a.t, b.t, y.t);
    ASSERT_TRUE(op.ok()) << op.error().message;
    ASSERT_TRUE(op->run().ok());
    EXPECT_EQ(y.data, want.data);
  }
}

}  // namespace
}  // namespace dfgap::engine::ops::xnn
