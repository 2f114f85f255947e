#include "model/engine/ops/elementwise.h"

#include <gtest/gtest.h>

#include "model/engine/ops/test_util.h"

namespace dfgap::engine::ops {
namespace {

using testing::Owned;

TEST(ElementwiseRef, AddAndMultiplySameShapeAndPerChannel) {
  Owned<float> a(Shape{2, 3}), same(Shape{2, 3}), per(Shape{3}), y(Shape{2, 3});
  a.data = {1, 2, 3, 4, 5, 6};
  same.data = {10, 20, 30, 40, 50, 60};
  per.data = {1, -1, 2};
  a.t.data = a.p(), same.t.data = same.p(), per.t.data = per.p();
  ASSERT_TRUE(add_ref(a.t, same.t, y.t).ok());
  EXPECT_EQ(y.data, (std::vector<float>{11, 22, 33, 44, 55, 66}));
  ASSERT_TRUE(multiply_ref(a.t, per.t, y.t).ok());
  EXPECT_EQ(y.data, (std::vector<float>{1, -2, 6, 4, -5, 12}));
  Owned<float> bad(Shape{2});
  EXPECT_FALSE(add_ref(a.t, bad.t, y.t).ok());
}

TEST(ElementwiseRef, ConcatChannelsInterleavesPixels) {
  Owned<float> a(Shape{1, 2, 1, 2}), b(Shape{1, 2, 1, 1}), y(Shape{1, 2, 1, 3});
  a.data = {1, 2, 3, 4};
  b.data = {9, 8};
  a.t.data = a.p(), b.t.data = b.p();
  ASSERT_TRUE(concat_channels_ref(a.t, b.t, y.t).ok());
  EXPECT_EQ(y.data, (std::vector<float>{1, 2, 9, 3, 4, 8}));
  Owned<float> other_rows(Shape{1, 1, 1, 1});
  EXPECT_FALSE(concat_channels_ref(a.t, other_rows.t, y.t).ok());
}

}  // namespace
}  // namespace dfgap::engine::ops
