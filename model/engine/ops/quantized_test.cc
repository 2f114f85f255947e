#include "model/engine/ops/quantized.h"

#include <cmath>

#include <gtest/gtest.h>

#include "model/engine/ops/linear.h"
#include "model/engine/ops/test_util.h"

namespace dfgap::engine::ops {
namespace {

using testing::Owned;
using testing::QuantizedProblem;

// The float problem the int8 one encodes: dequantized input, weights and bias.
struct Dequantized {
  Owned<float> x, w, b;
  explicit Dequantized(const QuantizedProblem& q) : x(q.x.t.shape), w(q.w.t.shape), b(q.bias.t.shape) {
    for (size_t i = 0; i < x.data.size(); ++i)
      x.data[i] = q.x.t.quant.scale * static_cast<float>(q.x.data[i] - q.x.t.quant.zero_point);
    const size_t per = w.data.size() / q.weight_scales.size();
    for (size_t i = 0; i < w.data.size(); ++i) w.data[i] = q.weight_scales[i / per] * q.w.data[i];
    for (size_t c = 0; c < b.data.size(); ++c)
      b.data[c] = q.x.t.quant.scale * q.weight_scales[c] * static_cast<float>(q.bias.data[c]);
  }
};

// The float result quantized to the output's scale: the int8 kernel must land within 1 LSB
// (float vs exact integer accumulation may move a value across a rounding boundary).
std::vector<int8_t> quantize(const Owned<float>& y, const Quantization& q, bool relu) {
  std::vector<int8_t> out;
  for (float v : y.data) {
    const float r = std::nearbyint(v / q.scale) + static_cast<float>(q.zero_point);
    out.push_back(static_cast<int8_t>(std::fmin(std::fmax(r, relu ? static_cast<float>(q.zero_point) : -128.0f), 127.0f)));
  }
  return out;
}

TEST(QuantizedRef, Conv2dAgreesWithTheFloatKernelOnDequantizedValues) {
  std::mt19937 rng(11);
  for (bool relu : {false, true}) {
    Conv2dParams p;
    p.stride_h = p.stride_w = 2;
    p.pad_top = p.pad_left = 1;
    p.pad_bottom = p.pad_right = 0;
    p.groups = 2;
    p.relu = relu;
    QuantizedProblem q(Shape{1, 7, 6, 8}, Shape{6, 3, 3, 4}, Shape{1, 3, 3, 6}, 36, rng);
    ASSERT_TRUE(conv2d_q8_ref(p, q.x.t, q.w.t, &q.bias.t, q.y.t).ok());
    Dequantized d(q);
    Owned<float> yf(q.y.t.shape);
    ASSERT_TRUE(conv2d_ref(p, d.x.t, d.w.t, &d.b.t, yf.t).ok());
    EXPECT_TRUE(testing::within_lsb(q.y.data, quantize(yf, q.y.t.quant, relu), 1)) << relu;
  }
}

TEST(QuantizedRef, LinearAgreesWithTheFloatKernelOnDequantizedValues) {
  std::mt19937 rng(12);
  QuantizedProblem q(Shape{3, 2, 19}, Shape{5, 19}, Shape{3, 2, 5}, 19, rng);
  ASSERT_TRUE(linear_q8_ref(q.x.t, q.w.t, &q.bias.t, q.y.t).ok());
  Dequantized d(q);
  Owned<float> yf(q.y.t.shape);
  ASSERT_TRUE(linear_ref(d.x.t, d.w.t, &d.b.t, yf.t).ok());
  EXPECT_TRUE(testing::within_lsb(q.y.data, quantize(yf, q.y.t.quant, false), 1));
}

TEST(QuantizedRef, RequantizeRoundsHalfToEvenAndClamps) {
  EXPECT_EQ(requantize(5, 0.5f, 0, -128, 127), 2);   // 2.5 -> 2
  EXPECT_EQ(requantize(7, 0.5f, 0, -128, 127), 4);   // 3.5 -> 4
  EXPECT_EQ(requantize(-5, 0.5f, 3, -128, 127), 1);  // -2.5 -> -2, + 3
  EXPECT_EQ(requantize(100000, 1.0f, -3, -128, 127), 127);
  EXPECT_EQ(requantize(-100000, 1.0f, -3, -3, 127), -3);  // ReLU clamps at the zero point
}

TEST(QuantizedRef, RefusesRequantizationScalesXnnpackCannotTake) {
  std::mt19937 rng(13);
  QuantizedProblem q(Shape{1, 4}, Shape{2, 4}, Shape{1, 2}, 4, rng);
  q.weight_scales[1] = 1e-30f;  // input * weight / output far below 2^-32
  Status s = linear_q8_ref(q.x.t, q.w.t, &q.bias.t, q.y.t);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("output channel 1"), std::string::npos) << s.error().message;
  q.weight_scales[1] = 1e6f;  // above 256
  EXPECT_FALSE(linear_q8_ref(q.x.t, q.w.t, &q.bias.t, q.y.t).ok());
  q.weight_scales[1] = 0.01f;
  q.w.t.quant.channel_scales = nullptr;
  EXPECT_FALSE(linear_q8_ref(q.x.t, q.w.t, &q.bias.t, q.y.t).ok());
}

}  // namespace
}  // namespace dfgap::engine::ops
