#include "quantize/weight_quantization.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "model/engine/ops/quantized.h"

namespace dfgap::quantize {
namespace {

TEST(WeightQuantization, RoundTripWithinHalfAStepPerChannel) {
  // Two channels of very different magnitude: per-channel scales keep the small one precise.
  const std::vector<float> w = {0.5f, -1.0f, 0.25f, 0.0f, 0.001f, -0.002f, 0.0015f, 0.0f};
  const std::vector<float> b = {0.1f, -0.0001f};
  const ActivationQuantization in{0.02f, -3}, out{0.05f, 7};
  Result<QuantizedLayer> q = quantize_layer(w, 2, b, in, out, "layer");
  ASSERT_TRUE(q) << q.error().message;
  EXPECT_FLOAT_EQ(q->weight_scales[0], 1.0f / 127.0f);
  EXPECT_FLOAT_EQ(q->weight_scales[1], 0.002f / 127.0f);
  EXPECT_EQ(q->weights[1], -127);
  EXPECT_EQ(q->weights[5], -127);
  const std::vector<float> back = dequantize_weights(*q, 2);
  for (size_t i = 0; i < w.size(); ++i)
    EXPECT_LE(std::fabs(back[i] - w[i]), 0.5f * q->weight_scales[i / 4] * 1.0001f) << i;
  // bias in units of input_scale * weight_scale
  for (size_t c = 0; c < 2; ++c) {
    const double unit = static_cast<double>(in.scale) * q->weight_scales[c];
    EXPECT_EQ(q->bias[c], static_cast<int32_t>(std::nearbyint(static_cast<double>(b[c]) / unit))) << c;
  }
  EXPECT_EQ(q->zero_range_channels, 0);
  EXPECT_EQ(q->saturated_bias, 0);
  for (int8_t v : q->weights) EXPECT_GE(v, -127);
}

TEST(WeightQuantization, ZeroRangeChannelGetsAScaleTheKernelsAccept) {
  const std::vector<float> w = {0.0f, 0.0f, 0.0f, 0.3f, -0.6f, 0.1f};
  const ActivationQuantization in{0.01f, 0}, out{0.1f, 0};
  Result<QuantizedLayer> q = quantize_layer(w, 2, {}, in, out, "layer");
  ASSERT_TRUE(q) << q.error().message;
  EXPECT_EQ(q->zero_range_channels, 1);
  EXPECT_GT(q->weight_scales[0], 0.0f);
  const float requant = in.scale * q->weight_scales[0] / out.scale;
  EXPECT_GE(requant, engine::ops::kMinRequantizationScale);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(q->weights[static_cast<size_t>(i)], 0);
  EXPECT_EQ(q->bias, (std::vector<int32_t>{0, 0}));
}

TEST(WeightQuantization, TinyWeightsNeverGiveARequantizationScaleBelowTheKernelsFloor) {
  // A channel of 1e-30 weights with a wide output: amax / 127 would give in*w/out ~ 1e-36.
  const std::vector<float> w = {1e-30f, -1e-30f};
  const ActivationQuantization in{1e-3f, 0}, out{100.0f, 0};
  Result<QuantizedLayer> q = quantize_layer(w, 1, {}, in, out, "layer");
  ASSERT_TRUE(q) << q.error().message;
  EXPECT_GE(in.scale * q->weight_scales[0] / out.scale, engine::ops::kMinRequantizationScale);
  EXPECT_EQ(q->weights[0], 0);
}

TEST(WeightQuantization, SaturatedBiasIsCountedAndClamped) {
  const std::vector<float> w = {1e-6f};
  const std::vector<float> b = {1e6f};
  Result<QuantizedLayer> q = quantize_layer(w, 1, b, {1e-6f, 0}, {1.0f, 0}, "layer");
  ASSERT_TRUE(q) << q.error().message;
  EXPECT_EQ(q->saturated_bias, 1);
  EXPECT_EQ(q->bias[0], 2147483647);
}

TEST(WeightQuantization, BadInputsAreNamed) {
  const std::vector<float> w = {1.0f, 2.0f, 3.0f};
  Result<QuantizedLayer> q = quantize_layer(w, 2, {}, {}, {}, "seg.x");
  ASSERT_FALSE(q);
  EXPECT_NE(q.error().message.find("seg.x: 3 weights do not split into 2"), std::string::npos) << q.error().message;
  const std::vector<float> nan = {1.0f, NAN};
  q = quantize_layer(nan, 1, {}, {}, {}, "seg.y");
  ASSERT_FALSE(q);
  EXPECT_NE(q.error().message.find("seg.y: channel 0 has a non-finite weight"), std::string::npos);
  // An output range so narrow that even the smallest weight scale overflows the requantization
  // scale's ceiling.
  const std::vector<float> big = {1e30f};
  q = quantize_layer(big, 1, {}, {1.0f, 0}, {1e-20f, 0}, "seg.z");
  ASSERT_FALSE(q);
  EXPECT_NE(q.error().message.find("seg.z: channel 0: requantization scale"), std::string::npos) << q.error().message;
}

}  // namespace
}  // namespace dfgap::quantize
