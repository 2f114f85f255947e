#include "model/engine/ops/xnnpack/conv2d.h"

#include <gtest/gtest.h>

#include "model/engine/ops/quantized.h"
#include "model/engine/ops/test_util.h"
#include "model/engine/ops/xnnpack/test_pools.h"

namespace dfgap::engine::ops::xnn {
namespace {

using ops::testing::Owned;
using ops::testing::QuantizedProblem;

struct ConvCase {
  const char* name;
  int64_t n, h, w, cin, cout, k;
  int stride, pad_tl, pad_br, dilation, groups;
  bool relu, bias;
};

// Odd sizes, stride 2, symmetric and asymmetric padding, dilation, groups, depthwise, 1x1, the
// ViT's 14x14 stride-14 patch embedding and Rolling-UNet's 3x3 stages.
const ConvCase kConvCases[] = {
    {"3x3_same", 1, 9, 11, 5, 7, 3, 1, 1, 1, 1, 1, false, true},
    {"3x3_stride2_odd", 2, 13, 7, 3, 16, 3, 2, 1, 1, 1, 1, true, true},
    {"3x3_asymmetric_pad", 1, 8, 8, 4, 6, 3, 2, 0, 1, 1, 1, false, false},
    {"dilated_groups", 1, 10, 9, 6, 4, 3, 1, 2, 2, 2, 2, false, true},
    {"depthwise", 1, 7, 6, 24, 24, 3, 1, 1, 1, 1, 24, false, true},
    {"depthwise_stride2_relu", 2, 9, 10, 16, 16, 3, 2, 1, 1, 1, 16, true, true},
    {"pointwise", 1, 5, 7, 17, 9, 1, 1, 0, 0, 1, 1, false, true},
    {"patch14", 1, 28, 28, 3, 8, 14, 14, 0, 0, 1, 1, false, true},
    {"wide", 1, 6, 6, 64, 32, 3, 1, 1, 1, 1, 1, true, true},
};

Conv2dParams params_of(const ConvCase& c) {
  Conv2dParams p;
  p.stride_h = p.stride_w = c.stride;
  p.pad_top = p.pad_left = c.pad_tl;
  p.pad_bottom = p.pad_right = c.pad_br;
  p.dilation_h = p.dilation_w = c.dilation;
  p.groups = c.groups;
  p.relu = c.relu;
  return p;
}

Shape out_shape(const ConvCase& c) {
  Result<Shape> s = conv2d_output_shape(params_of(c), Shape{c.n, c.h, c.w, c.cin},
                                        Shape{c.cout, c.k, c.k, c.cin / c.groups});
  EXPECT_TRUE(s.ok());
  return *s;
}

TEST(XnnConv2d, F32MatchesReferenceOnOneAndTwoThreads) {
  std::mt19937 rng(21);
  for (const ConvCase& c : kConvCases) {
    const Conv2dParams p = params_of(c);
    Owned<float> x(Shape{c.n, c.h, c.w, c.cin}), w(Shape{c.cout, c.k, c.k, c.cin / c.groups}), b(Shape{c.cout});
    ops::testing::fill_uniform(x, rng, -1, 1);
    ops::testing::fill_uniform(w, rng, -1, 1);
    ops::testing::fill_uniform(b, rng, -1, 1);
    Owned<float> want(out_shape(c)), y1(want.t.shape, -9.0f), y2(want.t.shape, -9.0f);
    ASSERT_TRUE(conv2d_ref(p, x.t, w.t, c.bias ? &b.t : nullptr, want.t).ok()) << c.name;
    Result<Operator> op1 = conv2d_f32(testing_pool(1), p, x.t, w.t, c.bias ? &b.t : nullptr, y1.t);
    Result<Operator> op2 = conv2d_f32(testing_pool(2), p, x.t, w.t, c.bias ? &b.t : nullptr, y2.t);
    ASSERT_TRUE(op1.ok()) << c.name << ": " << op1.error().message;
    ASSERT_TRUE(op2.ok()) << c.name << ": " << op2.error().message;
    ASSERT_TRUE(op1->run().ok());
    ASSERT_TRUE(op2->run().ok());
    EXPECT_TRUE(ops::testing::all_close(y1.data, want.data, 1e-5, 1e-5)) << c.name;
    EXPECT_TRUE(ops::testing::all_close(y2.data, y1.data, 1e-5, 1e-5)) << c.name << " (2 threads)";
  }
}

TEST(XnnConv2d, Qc8WithinOneLsbOfReferenceOnOneAndTwoThreads) {
  std::mt19937 rng(22);
  for (const ConvCase& c : kConvCases) {
    const Conv2dParams p = params_of(c);
    QuantizedProblem q(Shape{c.n, c.h, c.w, c.cin}, Shape{c.cout, c.k, c.k, c.cin / c.groups}, out_shape(c),
                       c.k * c.k * c.cin / c.groups, rng);
    Owned<int8_t> want = q.y, y2 = q.y;
    const Tensor* bias = c.bias ? &q.bias.t : nullptr;
    ASSERT_TRUE(conv2d_q8_ref(p, q.x.t, q.w.t, bias, want.t).ok()) << c.name;
    Result<Operator> op1 = conv2d_qc8(testing_pool(1), p, q.x.t, q.w.t, bias, q.y.t);
    Result<Operator> op2 = conv2d_qc8(testing_pool(2), p, q.x.t, q.w.t, bias, y2.t);
    ASSERT_TRUE(op1.ok()) << c.name << ": " << op1.error().message;
    ASSERT_TRUE(op2.ok()) << c.name << ": " << op2.error().message;
    ASSERT_TRUE(op1->run().ok());
    ASSERT_TRUE(op2->run().ok());
    EXPECT_TRUE(ops::testing::within_lsb(q.y.data, want.data, 1)) << c.name;
    EXPECT_TRUE(ops::testing::within_lsb(y2.data, q.y.data, 0)) << c.name << " (2 threads)";
  }
}

TEST(XnnConv2d, Qc8RefusesATinyRequantizationScaleWithAnError) {
  std::mt19937 rng(23);
  QuantizedProblem q(Shape{1, 4, 4, 2}, Shape{3, 1, 1, 2}, Shape{1, 4, 4, 3}, 2, rng);
  q.weight_scales[2] = 1e-35f;
  Result<Operator> op = conv2d_qc8(testing_pool(1), Conv2dParams{}, q.x.t, q.w.t, &q.bias.t, q.y.t);
  ASSERT_FALSE(op.ok());
  EXPECT_NE(op.error().message.find("output channel 2"), std::string::npos) << op.error().message;
}

TEST(XnnConv2d, RefusesMismatchedViewsBeforeXnnpack) {
  Owned<float> x(Shape{1, 4, 4, 3}), w(Shape{2, 3, 3, 3}), y(Shape{1, 4, 4, 2});
  Result<Operator> op = conv2d_f32(testing_pool(1), Conv2dParams{}, x.t, w.t, nullptr, y.t);  // no padding
  ASSERT_FALSE(op.ok());
  EXPECT_NE(op.error().message.find("conv2d output"), std::string::npos) << op.error().message;
}

}  // namespace
}  // namespace dfgap::engine::ops::xnn
