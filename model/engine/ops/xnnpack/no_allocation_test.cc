// After setup, running an XNNPACK operator performs no heap allocation. common/malloc_counter.h
// replaces glibc's malloc family in this binary; the executable's definitions interpose for
// every shared library, so XNNPACK's and pthreadpool's calls (and operator new's) are counted on
// every thread, workers included. Under AddressSanitizer the hooks are off and the test skips.
#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <vector>

#include <gtest/gtest.h>

#include "common/malloc_counter.h"
#include "model/engine/ops/quantized.h"
#include "model/engine/ops/test_util.h"
#include "model/engine/ops/xnnpack/activation.h"
#include "model/engine/ops/xnnpack/conv2d.h"
#include "model/engine/ops/xnnpack/convert.h"
#include "model/engine/ops/xnnpack/elementwise.h"
#include "model/engine/ops/xnnpack/linear.h"
#include "model/engine/ops/xnnpack/pool.h"
#include "model/engine/ops/xnnpack/resize.h"

namespace dfgap::engine::ops::xnn {
namespace {

using ops::testing::Owned;
using ops::testing::QuantizedProblem;

long count_calls(const auto& body) { return malloc_counter::allocations_in(body); }

class NoAllocation : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!malloc_counter::kAvailable) GTEST_SKIP() << "allocation hooks are off under the sanitizers";
  }
};

// The hook must see allocations made inside XNNPACK (another shared library) and on the heap
// through operator new, or the zero below would prove nothing.
TEST_F(NoAllocation, HookSeesXnnpackAndOperatorNew) {
  EXPECT_GT(count_calls([] { std::vector<int> v(100); v[3] = 1; }), 0);
  Result<ThreadPool> pool = ThreadPool::create(2);
  ASSERT_TRUE(pool.ok());
  Owned<float> x(Shape{1, 4, 4, 8}), y(Shape{1, 4, 4, 8});
  EXPECT_GT(count_calls([&] { Result<Operator> op = sigmoid_f32(*pool, x.t, y.t); ASSERT_TRUE(op.ok()); }), 0);
}

TEST_F(NoAllocation, HundredRunsOfEveryOperatorAllocateNothing) {
  for (size_t threads : {1u, 2u}) {
    Result<ThreadPool> pool = ThreadPool::create(threads);
    ASSERT_TRUE(pool.ok());
    std::mt19937 rng(81);
    Owned<float> x(Shape{1, 16, 16, 32}), y(Shape{1, 16, 16, 32}), w3(Shape{32, 3, 3, 32}), dw(Shape{32, 3, 3, 1});
    Owned<float> b(Shape{32}), pooled(Shape{1, 8, 8, 32}), up(Shape{1, 32, 32, 32}), cat(Shape{1, 16, 16, 64});
    Owned<float> fc(Shape{32, 32}), tokens(Shape{16 * 16, 32});
    for (Owned<float>* o : {&x, &w3, &dw, &b, &fc}) ops::testing::fill_uniform(*o, rng, -1, 1);
    QuantizedProblem q(Shape{1, 16, 16, 32}, Shape{32, 3, 3, 32}, Shape{1, 16, 16, 32}, 288, rng);
    QuantizedProblem ql(Shape{256, 32}, Shape{16, 32}, Shape{256, 16}, 32, rng);

    Conv2dParams same;
    same.pad_top = same.pad_bottom = same.pad_left = same.pad_right = 1;
    Conv2dParams depthwise = same;
    depthwise.groups = 32;
    std::vector<Result<Operator>> ops;
    ops.push_back(conv2d_f32(*pool, same, x.t, w3.t, &b.t, y.t));
    ops.push_back(conv2d_f32(*pool, depthwise, x.t, dw.t, &b.t, y.t));
    ops.push_back(conv2d_qc8(*pool, same, q.x.t, q.w.t, &q.bias.t, q.y.t));
    Tensor flat = x.t, flat_out = tokens.t;
    flat.shape = Shape{256, 32};
    ops.push_back(linear_f32(*pool, flat, fc.t, &b.t, flat_out));
    ops.push_back(linear_qc8(*pool, ql.x.t, ql.w.t, &ql.bias.t, ql.y.t));
    ops.push_back(add_f32(*pool, x.t, y.t, y.t));
    ops.push_back(multiply_f32(*pool, x.t, b.t, y.t));
    ops.push_back(concat_channels_f32(*pool, x.t, y.t, cat.t));
    ops.push_back(sigmoid_f32(*pool, x.t, y.t));
    ops.push_back(relu_f32(*pool, x.t, y.t));
    ops.push_back(softmax_f32(*pool, x.t, y.t));
    ops.push_back(max_pool2d_f32(*pool, {2, 2}, x.t, pooled.t));
    ops.push_back(avg_pool2d_f32(*pool, {2, 2}, x.t, pooled.t));
    ops.push_back(resize_bilinear2x_f32(*pool, x.t, up.t));
    ops.push_back(quantize_f32(*pool, x.t, q.x.t));
    ops.push_back(dequantize_f32(*pool, q.y.t, y.t));
    for (size_t i = 0; i < ops.size(); ++i) {
      ASSERT_TRUE(ops[i].ok()) << i << ": " << ops[i].error().message;
      ASSERT_TRUE(ops[i]->run().ok());  // warm-up, outside the count
      bool all_ok = true;
      const long calls = count_calls([&] {
        for (int r = 0; r < 100; ++r) all_ok = ops[i]->run().ok() && all_ok;
      });
      EXPECT_TRUE(all_ok);
      EXPECT_EQ(calls, 0) << "operator " << i << " with " << threads << " threads";
    }
  }
}

}  // namespace
}  // namespace dfgap::engine::ops::xnn
