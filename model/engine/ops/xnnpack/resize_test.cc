#include "model/engine/ops/xnnpack/resize.h"

#include <gtest/gtest.h>

#include "model/engine/ops/check.h"
#include "model/engine/ops/test_util.h"
#include "model/engine/ops/xnnpack/test_pools.h"

namespace dfgap::engine::ops::xnn {
namespace {

using ops::testing::Owned;

// The reference matches torch's align_corners=False (ops/resize_test.cc); this checks XNNPACK's
// half-pixel mode and its edge clamping against it, on odd, even and single-pixel sizes.
TEST(XnnResize, Bilinear2xMatchesReference) {
  std::mt19937 rng(71);
  for (const Shape& s : {Shape{2, 5, 4, 3}, Shape{1, 20, 20, 32}, Shape{1, 1, 3, 2}, Shape{1, 7, 1, 5}}) {
    Owned<float> x(s), want(Shape{s[0], 2 * s[1], 2 * s[2], s[3]}), y(want.t.shape);
    ops::testing::fill_uniform(x, rng, -2, 2);
    ASSERT_TRUE(resize_bilinear2x_ref(x.t, want.t).ok());
    for (size_t threads : {1u, 2u}) {
      Result<Operator> op = resize_bilinear2x_f32(testing_pool(threads), x.t, y.t);
      ASSERT_TRUE(op.ok()) << op.error().message;
      ASSERT_TRUE(op->run().ok());
      EXPECT_TRUE(ops::testing::all_close(y.data, want.data, 1e-5, 1e-6)) << ops::shape_string(s);
    }
  }
}

}  // namespace
}  // namespace dfgap::engine::ops::xnn
