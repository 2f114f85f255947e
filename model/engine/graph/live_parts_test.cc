// The pose stage's int8 live operators (live_parts.h) against the reference kernels over the
// leading parts, with the part count changing between runs as it does between frames (the
// operators are set up again then): converts within one step of the reference's rounding, the
// qc8 linear and convolution within one int8 step (XNNPACK's fixed-point requantization and the
// reference's float one round differently on ties).
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "model/engine/graph/live_parts.h"
#include "model/engine/ops/convert.h"
#include "model/engine/ops/quantized.h"
#include "model/engine/ops/xnnpack/operator.h"
#include "model/engine/ops/xnnpack/thread_pool.h"

namespace dfgap::engine::graph {
namespace {

constexpr int kMaxParts = 4;
constexpr int kCounts[] = {kMaxParts, 1, 3, 0, 2};

// Zeroed storage with XNNPACK's read padding past the end.
template <typename T>
std::vector<T> buffer(int64_t n) {
  return std::vector<T>(static_cast<size_t>(n) + ops::xnn::kReadPadBytes / sizeof(T) + 1, T{});
}

class LiveInt8Operators : public ::testing::Test {
 protected:
  void SetUp() override {
    Result<ops::xnn::ThreadPool> p = ops::xnn::ThreadPool::create(2);
    ASSERT_TRUE(p.ok()) << p.error().message;
    pool_ = std::make_unique<ops::xnn::ThreadPool>(std::move(*p));
  }
  std::mt19937 rng_{7};
  std::unique_ptr<ops::xnn::ThreadPool> pool_;

  template <typename T>
  void fill(std::vector<T>& v, int64_t n, double lo, double hi) {
    std::uniform_real_distribution<double> d(lo, hi);
    for (int64_t i = 0; i < n; ++i) v[static_cast<size_t>(i)] = static_cast<T>(std::lround(d(rng_)));
  }
};

// Largest |a - b| over the first n values.
template <typename T>
int max_diff(const std::vector<T>& a, const std::vector<T>& b, int64_t n) {
  int d = 0;
  for (int64_t i = 0; i < n; ++i) d = std::max(d, std::abs(int(a[size_t(i)]) - int(b[size_t(i)])));
  return d;
}

TEST_F(LiveInt8Operators, ConvertsMatchTheReference) {
  const int64_t tokens = 5, c = 24, per_part = tokens * c, n = kMaxParts * per_part;
  std::vector<float> x = buffer<float>(n), back = buffer<float>(n), back_ref = buffer<float>(n);
  std::uniform_real_distribution<float> d(-3.0f, 5.0f);
  for (int64_t i = 0; i < n; ++i) x[size_t(i)] = d(rng_);
  std::vector<int8_t> q = buffer<int8_t>(n), q_ref = buffer<int8_t>(n);
  const Quantization qp{0.03f, -11, nullptr, 0};
  const Tensor xt{DType::kF32, Shape{kMaxParts, tokens, c}, x.data(), {}};
  const Tensor qt{DType::kI8, Shape{kMaxParts, tokens, c}, q.data(), qp};
  const Tensor bt{DType::kF32, Shape{kMaxParts, tokens, c}, back.data(), {}};
  Result<LiveOperator> quantize = live_quantize_f32(*pool_, xt, qt);
  ASSERT_TRUE(quantize.ok()) << quantize.error().message;
  Result<LiveOperator> dequantize = live_dequantize_f32(*pool_, qt, bt);
  ASSERT_TRUE(dequantize.ok()) << dequantize.error().message;
  for (int parts : kCounts) {
    std::fill(q.begin(), q.end(), int8_t{0});
    std::fill(back.begin(), back.end(), 0.0f);
    ASSERT_TRUE(quantize->run(parts).ok());
    ASSERT_TRUE(dequantize->run(parts).ok());
    const Tensor qr{DType::kI8, Shape{parts, tokens, c}, q_ref.data(), qp};
    if (parts > 0) {
      ASSERT_TRUE(ops::quantize_ref(leading(xt, parts), qr).ok());
      ASSERT_TRUE(ops::dequantize_ref(leading(qt, parts), Tensor{DType::kF32, Shape{parts, tokens, c}, back_ref.data(), {}}).ok());
    }
    EXPECT_LE(max_diff(q, q_ref, parts * per_part), 1) << parts << " parts";
    for (int64_t i = 0; i < parts * per_part; ++i) ASSERT_NEAR(back[size_t(i)], back_ref[size_t(i)], 1e-6f) << i;
    for (int64_t i = parts * per_part; i < n; ++i) ASSERT_EQ(q[size_t(i)], 0) << "wrote past the live parts";
  }
}

TEST_F(LiveInt8Operators, Qc8LinearMatchesTheReference) {
  const int64_t tokens = 7, in = 48, out = 40, n_in = kMaxParts * tokens * in, n_out = kMaxParts * tokens * out;
  std::vector<int8_t> x = buffer<int8_t>(n_in), w = buffer<int8_t>(in * out);
  fill(x, n_in, -128, 127);
  fill(w, in * out, -127, 127);
  std::vector<int32_t> bias = buffer<int32_t>(out);
  fill(bias, out, -2000, 2000);
  std::vector<float> scales(static_cast<size_t>(out));
  for (int64_t o = 0; o < out; ++o) scales[size_t(o)] = 0.002f + 0.0005f * float(o % 7);
  const Tensor xt{DType::kI8, Shape{kMaxParts, tokens, in}, x.data(), {0.05f, 3, nullptr, 0}};
  const Tensor wt{DType::kI8, Shape{out, in}, w.data(), {1.0f, 0, scales.data(), 0}};
  const Tensor bt{DType::kI32, Shape{out}, bias.data(), {}};
  std::vector<int8_t> y = buffer<int8_t>(n_out), y_ref = buffer<int8_t>(n_out);
  const Quantization yq{0.11f, -5, nullptr, 0};
  const Tensor yt{DType::kI8, Shape{kMaxParts, tokens, out}, y.data(), yq};
  Result<LiveOperator> op = live_linear_qc8(*pool_, xt, wt, &bt, yt);
  ASSERT_TRUE(op.ok()) << op.error().message;
  for (int parts : kCounts) {
    std::fill(y.begin(), y.end(), int8_t{0});
    ASSERT_TRUE(op->run(parts).ok());
    if (parts > 0) {
      ASSERT_TRUE(ops::linear_q8_ref(leading(xt, parts), wt, &bt, Tensor{DType::kI8, Shape{parts, tokens, out}, y_ref.data(), yq}).ok());
    }
    EXPECT_LE(max_diff(y, y_ref, parts * tokens * out), 1) << parts << " parts";
    for (int64_t i = parts * tokens * out; i < n_out; ++i) ASSERT_EQ(y[size_t(i)], 0) << "wrote past the live parts";
  }
}

TEST_F(LiveInt8Operators, Qc8ConvolutionMatchesTheReference) {
  // The patch embedding's geometry, smaller: 4 x 4 stride 4 over 12 x 12 x 3 crops.
  const int64_t size = 12, k = 4, cin = 3, cout = 16, grid = size / k;
  const int64_t n_in = kMaxParts * size * size * cin, n_out = kMaxParts * grid * grid * cout;
  ops::Conv2dParams p;
  p.stride_h = p.stride_w = static_cast<int>(k);
  std::vector<int8_t> x = buffer<int8_t>(n_in), w = buffer<int8_t>(cout * k * k * cin);
  fill(x, n_in, -128, 127);
  fill(w, cout * k * k * cin, -127, 127);
  std::vector<int32_t> bias = buffer<int32_t>(cout);
  fill(bias, cout, -3000, 3000);
  std::vector<float> scales(static_cast<size_t>(cout));
  for (int64_t o = 0; o < cout; ++o) scales[size_t(o)] = 0.003f + 0.0007f * float(o % 5);
  const Tensor xt{DType::kI8, Shape{kMaxParts, size, size, cin}, x.data(), {0.02f, -7, nullptr, 0}};
  const Tensor wt{DType::kI8, Shape{cout, k, k, cin}, w.data(), {1.0f, 0, scales.data(), 0}};
  const Tensor bt{DType::kI32, Shape{cout}, bias.data(), {}};
  std::vector<int8_t> y = buffer<int8_t>(n_out), y_ref = buffer<int8_t>(n_out);
  const Quantization yq{0.09f, 2, nullptr, 0};
  const Tensor yt{DType::kI8, Shape{kMaxParts, grid, grid, cout}, y.data(), yq};
  Result<LiveOperator> op = live_conv2d_qc8(*pool_, p, xt, wt, &bt, yt);
  ASSERT_TRUE(op.ok()) << op.error().message;
  for (int parts : kCounts) {
    std::fill(y.begin(), y.end(), int8_t{0});
    ASSERT_TRUE(op->run(parts).ok());
    if (parts > 0) {
      ASSERT_TRUE(ops::conv2d_q8_ref(p, leading(xt, parts), wt, &bt,
                                     Tensor{DType::kI8, Shape{parts, grid, grid, cout}, y_ref.data(), yq})
                      .ok());
    }
    EXPECT_LE(max_diff(y, y_ref, parts * grid * grid * cout), 1) << parts << " parts";
    for (int64_t i = parts * grid * grid * cout; i < n_out; ++i) ASSERT_EQ(y[size_t(i)], 0) << "wrote past the live parts";
  }
}

TEST_F(LiveInt8Operators, RefuseARequantizationScaleTheKernelsReject) {
  const int64_t in = 8, out = 4;
  std::vector<int8_t> x = buffer<int8_t>(2 * in), w = buffer<int8_t>(in * out), y = buffer<int8_t>(2 * out);
  std::vector<int32_t> bias = buffer<int32_t>(out);
  std::vector<float> scales(static_cast<size_t>(out), 1e-12f);  // 1e-12 * 1e-3 / 1: below 2^-32
  const Tensor xt{DType::kI8, Shape{2, in}, x.data(), {1e-3f, 0, nullptr, 0}};
  const Tensor wt{DType::kI8, Shape{out, in}, w.data(), {1.0f, 0, scales.data(), 0}};
  const Tensor bt{DType::kI32, Shape{out}, bias.data(), {}};
  const Tensor yt{DType::kI8, Shape{2, out}, y.data(), {1.0f, 0, nullptr, 0}};
  EXPECT_FALSE(live_linear_qc8(*pool_, xt, wt, &bt, yt).ok());
}

}  // namespace
}  // namespace dfgap::engine::graph
