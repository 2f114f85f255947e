#include "quantize/activation_observer.h"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace dfgap::quantize {
namespace {

// Calibrates on `frames` (two passes, as the quantizer does).
ActivationObserver observe(const std::vector<std::vector<float>>& frames, int bins = 2048) {
  ActivationObserver o;
  for (const auto& f : frames) EXPECT_TRUE(o.observe_range(f).ok());
  o.begin_histogram(bins);
  for (const auto& f : frames) o.observe_histogram(f);
  return o;
}

double quantization_mse(const std::vector<float>& x, ActivationQuantization q) {
  double s = 0.0;
  for (float v : x) {
    const double d = v - dequantize_value(quantize_value(v, q), q);
    s += d * d;
  }
  return s / static_cast<double>(x.size());
}

TEST(ActivationRange, ZeroIsExactAndTheRangeCovered) {
  const ActivationQuantization q = quantization_for_range(-1.0f, 3.0f);
  EXPECT_FLOAT_EQ(q.scale, 4.0f / 255.0f);
  EXPECT_EQ(dequantize_value(quantize_value(0.0f, q), q), 0.0f);
  EXPECT_NEAR(dequantize_value(quantize_value(-1.0f, q), q), -1.0f, q.scale);
  EXPECT_NEAR(dequantize_value(quantize_value(3.0f, q), q), 3.0f, q.scale);
  // all-positive ranges still contain 0 (ReLU outputs)
  const ActivationQuantization r = quantization_for_range(0.5f, 2.0f);
  EXPECT_EQ(r.zero_point, -128);
  EXPECT_FLOAT_EQ(r.scale, 2.0f / 255.0f);
  // a tensor that was always 0
  const ActivationQuantization z = quantization_for_range(0.0f, 0.0f);
  EXPECT_EQ(z.scale, 1.0f);
  EXPECT_EQ(z.zero_point, 0);
}

TEST(ActivationObserver, OneFrameOfCalibrationIsEnough) {
  const ActivationObserver o = observe({{-2.0f, 0.0f, 1.0f, 6.0f}});
  EXPECT_EQ(o.count(), 4);
  for (CalibrationMethod m : {CalibrationMethod::kMinMax, CalibrationMethod::kPercentile, CalibrationMethod::kMse}) {
    const ActivationQuantization q = o.choose({m, 99.99, 2048});
    EXPECT_GT(q.scale, 0.0f) << calibration_method_name(m);
    EXPECT_LE(q.scale, 8.0f / 255.0f * 1.0001f) << calibration_method_name(m);
  }
  const ActivationQuantization mm = o.choose({CalibrationMethod::kMinMax, 99.99, 2048});
  EXPECT_FLOAT_EQ(mm.scale, 8.0f / 255.0f);
}

TEST(ActivationObserver, ZeroRangeTensor) {
  const ActivationObserver o = observe({{0.0f, 0.0f}, {0.0f}});
  for (CalibrationMethod m : {CalibrationMethod::kMinMax, CalibrationMethod::kPercentile, CalibrationMethod::kMse}) {
    const ActivationQuantization q = o.choose({m, 99.9, 64});
    EXPECT_EQ(q.scale, 1.0f);
    EXPECT_EQ(q.zero_point, 0);
  }
}

TEST(ActivationObserver, NonFiniteCalibrationValueIsAnError) {
  ActivationObserver o;
  const std::vector<float> bad = {1.0f, INFINITY};
  const Status s = o.observe_range(bad);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("not finite"), std::string::npos);
}

TEST(ActivationObserver, PercentileClipsAnOutlierThatMinMaxKeeps) {
  // Gaussian activations with one far outlier: min-max spends the 256 levels on the outlier.
  std::mt19937 rng(7);
  std::normal_distribution<float> n(0.0f, 1.0f);
  std::vector<float> x(100000);
  for (float& v : x) v = n(rng);
  x[17] = 80.0f;
  const ActivationObserver o = observe({x});
  const ActivationQuantization mm = o.choose({CalibrationMethod::kMinMax, 99.99, 2048});
  const ActivationQuantization pc = o.choose({CalibrationMethod::kPercentile, 99.99, 2048});
  EXPECT_LT(pc.scale, mm.scale / 5.0f);
  EXPECT_NEAR(pc.scale * (127.0f - static_cast<float>(pc.zero_point)), 3.8f, 0.3f);  // ~ the 99.99th percentile
}

TEST(ActivationObserver, MseMinimisesTheQuantizationErrorOfHeavyTails) {
  // Squared-exponential activations (long tails on both sides, one heavier): clipping the tails
  // buys resolution for the bulk. The MSE choice must beat min-max and be no worse than the
  // percentile clip or any clip on a grid, measured by quantizing the data itself.
  std::mt19937 rng(11);
  std::exponential_distribution<float> e(1.0f);
  std::bernoulli_distribution sign(0.4);
  std::vector<float> x(200000);
  for (float& v : x) {
    const float m = e(rng);
    v = sign(rng) ? -m * m : 1.5f * m * m;
  }
  const ActivationObserver o = observe({std::vector<float>(x.begin(), x.begin() + 100000),
                                        std::vector<float>(x.begin() + 100000, x.end())});
  const ActivationQuantization mm = o.choose({CalibrationMethod::kMinMax, 99.99, 2048});
  const ActivationQuantization pc = o.choose({CalibrationMethod::kPercentile, 99.99, 2048});
  const ActivationQuantization mse = o.choose({CalibrationMethod::kMse, 99.99, 2048});
  const double e_mm = quantization_mse(x, mm), e_pc = quantization_mse(x, pc), e_mse = quantization_mse(x, mse);
  EXPECT_LT(e_mse, 0.9 * e_mm) << e_mse << " vs min-max " << e_mm;
  EXPECT_LE(e_mse, 1.02 * e_pc) << e_mse << " vs percentile " << e_pc;
  // and no range on a 10 x 10 grid of shrunk ends does better (2 % for the histogram's bins)
  for (int i = 1; i <= 10; ++i)
    for (int j = 1; j <= 10; ++j) {
      const ActivationQuantization q = quantization_for_range(o.min() * static_cast<float>(i) / 10.0f,
                                                              o.max() * static_cast<float>(j) / 10.0f);
      EXPECT_LE(e_mse, 1.02 * quantization_mse(x, q)) << i << " " << j;
    }
}

TEST(ActivationObserver, MethodNames) {
  EXPECT_EQ(*parse_calibration_method("percentile"), CalibrationMethod::kPercentile);
  const Result<CalibrationMethod> bad = parse_calibration_method("kl");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().message, "unknown calibration method 'kl' (use minmax, percentile or mse)");
}

TEST(Sqnr, KnownRatio) {
  const std::vector<float> ref = {1.0f, -1.0f, 1.0f, -1.0f};
  const std::vector<float> test = {1.1f, -0.9f, 1.1f, -0.9f};  // noise power 0.01 -> 20 dB
  EXPECT_NEAR(sqnr_db(ref, test), 20.0, 1e-4);
  EXPECT_TRUE(std::isinf(sqnr_db(ref, ref)));
}

}  // namespace
}  // namespace dfgap::quantize
