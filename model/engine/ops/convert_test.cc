#include "model/engine/ops/convert.h"

#include <gtest/gtest.h>

#include "model/engine/ops/test_util.h"

namespace dfgap::engine::ops {
namespace {

using testing::Owned;

TEST(ConvertRef, QuantizeRoundsHalfToEvenClampsAndDequantizeInverts) {
  Owned<float> x(Shape{6});
  x.data = {0.25f, 0.75f, -0.25f, 100.0f, -100.0f, 1.0f};
  x.t.data = x.p();
  Owned<int8_t> q(Shape{6});
  q.t.quant = {0.5f, 2, nullptr, 0};
  ASSERT_TRUE(quantize_ref(x.t, q.t).ok());
  // 0.5 -> 0 (+2), 1.5 -> 2 (+2), -0.5 -> -0 (+2), saturate, saturate, 2 (+2)
  EXPECT_EQ(q.data, (std::vector<int8_t>{2, 4, 2, 127, -128, 4}));
  Owned<float> back(Shape{6});
  ASSERT_TRUE(dequantize_ref(q.t, back.t).ok());
  EXPECT_EQ(back.data, (std::vector<float>{0.0f, 1.0f, 0.0f, 62.5f, -65.0f, 1.0f}));
}

TEST(ConvertRef, RefusesAZeroScale) {
  Owned<float> x(Shape{2});
  Owned<int8_t> q(Shape{2});
  q.t.quant.scale = 0.0f;
  EXPECT_FALSE(quantize_ref(x.t, q.t).ok());
}

}  // namespace
}  // namespace dfgap::engine::ops
