// The XNNPACK conv5_mask against the reference deconv2x2_relu (itself checked against torch's
// ConvTranspose2d in ../mask_head_test.cc), on 1 and 2 threads.
#include "model/engine/detect/xnnpack/mask_head.h"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "model/engine/detect/mask_head.h"
#include "model/engine/ops/xnnpack/test_pools.h"

namespace dfgap::engine::detect::xnn {
namespace {

Tensor view(std::vector<float>& v, const Shape& s) { return Tensor{DType::kF32, s, v.data(), {}}; }

TEST(DetectXnnMaskHead, DeconvMatchesReferenceOnOneAndTwoThreads) {
  std::mt19937 rng(41);
  std::uniform_real_distribution<float> u(-1, 1);
  struct Case {
    int n, h, w, cin, cout;
  };
  // the edge model's conv5_mask on 3 RoIs, and odd sizes
  for (const Case c : {Case{3, 14, 14, 64, 64}, Case{2, 5, 3, 7, 9}, Case{1, 1, 1, 1, 1}}) {
    const auto per_in = static_cast<size_t>(c.h * c.w * c.cin), per_out = static_cast<size_t>(4 * c.h * c.w * c.cout);
    std::vector<float> x(c.n * per_in + 16), w(static_cast<size_t>(c.cout * 4 * c.cin)), b(static_cast<size_t>(c.cout));
    for (float& v : x) v = u(rng);
    for (float& v : w) v = u(rng);
    for (float& v : b) v = u(rng);
    std::vector<float> want(c.n * per_out), got1(want.size()), got2(want.size());
    for (int i = 0; i < c.n; ++i)
      detect::deconv2x2_relu(x.data() + i * per_in, c.h, c.w, c.cin, w.data(), b.data(), c.cout, want.data() + i * per_out);
    const Shape in{c.n, c.h, c.w, c.cin}, out{c.n, 2 * c.h, 2 * c.w, c.cout};
    const Tensor xt = view(x, in), wt = view(w, Shape{c.cout, 2, 2, c.cin}), bt = view(b, Shape{c.cout});
    Result<ops::xnn::Operator> op1 = deconv2x2_relu(ops::xnn::testing_pool(1), xt, wt, bt, view(got1, out));
    Result<ops::xnn::Operator> op2 = deconv2x2_relu(ops::xnn::testing_pool(2), xt, wt, bt, view(got2, out));
    ASSERT_TRUE(op1.ok()) << op1.error().message;
    ASSERT_TRUE(op2.ok()) << op2.error().message;
    ASSERT_TRUE(op1->run().ok() && op2->run().ok());
    for (size_t i = 0; i < want.size(); ++i) {
      ASSERT_NEAR(got1[i], want[i], 1e-5 + 1e-5 * std::abs(want[i])) << i;
      ASSERT_NEAR(got2[i], want[i], 1e-5 + 1e-5 * std::abs(want[i])) << i;
    }
  }
}

TEST(DetectXnnMaskHead, WrongShapesAreRefused) {
  std::vector<float> x(4 * 4 * 3 + 16), w(5 * 4 * 3), b(5), y(8 * 8 * 5);
  const Tensor xt = view(x, Shape{1, 4, 4, 3}), wt = view(w, Shape{5, 2, 2, 3}), bt = view(b, Shape{5});
  EXPECT_FALSE(deconv2x2_relu(ops::xnn::testing_pool(1), xt, wt, bt, view(y, Shape{1, 4, 4, 5})).ok());
  EXPECT_FALSE(deconv2x2_relu(ops::xnn::testing_pool(1), xt, view(w, Shape{5, 2, 2, 4}), bt,
                              view(y, Shape{1, 8, 8, 5})).ok());
  EXPECT_TRUE(deconv2x2_relu(ops::xnn::testing_pool(1), xt, wt, bt, view(y, Shape{1, 8, 8, 5})).ok());
}

}  // namespace
}  // namespace dfgap::engine::detect::xnn
