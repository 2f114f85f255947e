#include "model/engine/ops/xnnpack/convert.h"

#include <gtest/gtest.h>

#include "model/engine/ops/test_util.h"
#include "model/engine/ops/xnnpack/test_pools.h"

namespace dfgap::engine::ops::xnn {
namespace {

using ops::testing::Owned;

TEST(XnnConvert, QuantizeWithinOneLsbAndDequantizeExact) {
  std::mt19937 rng(91);
  for (const Shape& s : {Shape{3, 17}, Shape{1, 6, 5, 40}}) {
    Owned<float> x(s), back_ref(s), back(s);
    ops::testing::fill_uniform(x, rng, -9, 9);  // beyond the range, so both ends saturate
    Owned<int8_t> want(s), q(s);
    want.t.quant = q.t.quant = {0.06f, -5, nullptr, 0};
    ASSERT_TRUE(quantize_ref(x.t, want.t).ok());
    ASSERT_TRUE(dequantize_ref(want.t, back_ref.t).ok());
    for (size_t threads : {1u, 2u}) {
      Result<Operator> qo = quantize_f32(testing_pool(threads), x.t, q.t);
      Result<Operator> dq = dequantize_f32(testing_pool(threads), want.t, back.t);
      ASSERT_TRUE(qo.ok()) << qo.error().message;
      ASSERT_TRUE(dq.ok()) << dq.error().message;
      ASSERT_TRUE(qo->run().ok() && dq->run().ok());
      EXPECT_TRUE(ops::testing::within_lsb(q.data, want.data, 1));
      EXPECT_TRUE(ops::testing::all_close(back.data, back_ref.data, 1e-6, 0));
    }
  }
}

}  // namespace
}  // namespace dfgap::engine::ops::xnn
