#include "model/engine/ops/xnnpack/activation.h"

#include <gtest/gtest.h>

#include "model/engine/ops/check.h"
#include "model/engine/ops/test_util.h"
#include "model/engine/ops/xnnpack/test_pools.h"

namespace dfgap::engine::ops::xnn {
namespace {

using ops::testing::Owned;

using Ref = Status (*)(const Tensor&, const Tensor&);
using Xnn = Result<Operator> (*)(const ThreadPool&, const Tensor&, const Tensor&);

// Odd row lengths, a large range so sigmoid saturates and softmax needs its max subtraction.
void expect_matches(Ref ref, Xnn xnn, double rel, double abs, double range) {
  std::mt19937 rng(41);
  for (const Shape& s : {Shape{3, 17}, Shape{2, 5, 7, 1}, Shape{1, 4, 4, 64}, Shape{197, 197}}) {
    Owned<float> x(s), want(s), y1(s), y2(s);
    ops::testing::fill_uniform(x, rng, -range, range);
    ASSERT_TRUE(ref(x.t, want.t).ok());
    Result<Operator> op1 = xnn(testing_pool(1), x.t, y1.t), op2 = xnn(testing_pool(2), x.t, y2.t);
    ASSERT_TRUE(op1.ok() && op2.ok());
    ASSERT_TRUE(op1->run().ok() && op2->run().ok());
    EXPECT_TRUE(ops::testing::all_close(y1.data, want.data, rel, abs)) << ops::shape_string(s);
    EXPECT_TRUE(ops::testing::all_close(y2.data, y1.data, 0, 0)) << ops::shape_string(s);
  }
}

// XNNPACK's sigmoid and exp are polynomial approximations: a few ulp, not correctly rounded.
TEST(XnnActivation, SigmoidMatchesReference) { expect_matches(sigmoid_ref, sigmoid_f32, 1e-5, 1e-7, 20); }
TEST(XnnActivation, ReluMatchesReferenceExactly) { expect_matches(relu_ref, relu_f32, 0, 0, 5); }
TEST(XnnActivation, SoftmaxMatchesReference) { expect_matches(softmax_ref, softmax_f32, 1e-5, 1e-7, 40); }

}  // namespace
}  // namespace dfgap::engine::ops::xnn
