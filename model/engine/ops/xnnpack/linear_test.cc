#include "model/engine/ops/xnnpack/linear.h"

#include <gtest/gtest.h>

#include "model/engine/ops/quantized.h"
#include "model/engine/ops/test_util.h"
#include "model/engine/ops/xnnpack/test_pools.h"

namespace dfgap::engine::ops::xnn {
namespace {

using ops::testing::Owned;
using ops::testing::QuantizedProblem;

struct LinearCase {
  Shape in;
  int64_t out;
  bool relu;
  int64_t in_features() const { return in[in.rank - 1]; }
  Shape out_shape() const {
    Shape s = in;
    s[in.rank - 1] = out;
    return s;
  }
};
// Token tensors of the ViT (rows x dim), NHWC pixels of Lo2's per-pixel linears, odd sizes.
const LinearCase kLinearCases[] = {{Shape{2, 7, 24}, 72, false}, {Shape{1, 5, 3, 13}, 11, true}, {Shape{1, 1}, 1, false},
                       {Shape{50, 96}, 48, false}};

TEST(XnnLinear, F32MatchesReferenceOnOneAndTwoThreads) {
  std::mt19937 rng(31);
  for (const LinearCase& c : kLinearCases) {
    const int64_t in = c.in_features();
    const Shape out_shape = c.out_shape();
    Owned<float> x(c.in), w(Shape{c.out, in}), b(Shape{c.out}), want(out_shape), y1(out_shape), y2(out_shape);
    ops::testing::fill_uniform(x, rng, -2, 2);
    ops::testing::fill_uniform(w, rng, -1, 1);
    ops::testing::fill_uniform(b, rng, -1, 1);
    ASSERT_TRUE(linear_ref(x.t, w.t, &b.t, want.t, c.relu).ok());
    Result<Operator> op1 = linear_f32(testing_pool(1), x.t, w.t, &b.t, y1.t, c.relu);
    Result<Operator> op2 = linear_f32(testing_pool(2), x.t, w.t, &b.t, y2.t, c.relu);
    ASSERT_TRUE(op1.ok() && op2.ok());
    ASSERT_TRUE(op1->run().ok() && op2->run().ok());
    EXPECT_TRUE(ops::testing::all_close(y1.data, want.data, 1e-5, 1e-5));
    EXPECT_TRUE(ops::testing::all_close(y2.data, y1.data, 1e-5, 1e-5));
  }
}

TEST(XnnLinear, Qc8WithinOneLsbOfReferenceOnOneAndTwoThreads) {
  std::mt19937 rng(32);
  for (const LinearCase& c : kLinearCases) {
    const int64_t in = c.in_features();
    const Shape out_shape = c.out_shape();
    QuantizedProblem q(c.in, Shape{c.out, in}, out_shape, in, rng);
    Owned<int8_t> want = q.y, y2 = q.y;
    ASSERT_TRUE(linear_q8_ref(q.x.t, q.w.t, &q.bias.t, want.t, c.relu).ok());
    Result<Operator> op1 = linear_qc8(testing_pool(1), q.x.t, q.w.t, &q.bias.t, q.y.t, c.relu);
    Result<Operator> op2 = linear_qc8(testing_pool(2), q.x.t, q.w.t, &q.bias.t, y2.t, c.relu);
    ASSERT_TRUE(op1.ok()) << op1.error().message;
    ASSERT_TRUE(op2.ok()) << op2.error().message;
    ASSERT_TRUE(op1->run().ok() && op2->run().ok());
    EXPECT_TRUE(ops::testing::within_lsb(q.y.data, want.data, 1));
    EXPECT_TRUE(ops::testing::within_lsb(y2.data, q.y.data, 0));
  }
}

}  // namespace
}  // namespace dfgap::engine::ops::xnn
