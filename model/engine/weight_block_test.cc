#include "model/engine/weight_block.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "model/engine/half.h"
#include "model/engine/test_scripts.h"
#include "model/engine/weight_layout.h"

namespace dfgap::engine {
namespace {

namespace fs = std::filesystem;

using test_scripts::python_table;
using test_scripts::run_python;
using test_scripts::temp_path;

TEST(HalfToFloat, KnownValues) {
  EXPECT_EQ(half_to_float(0x3c00), 1.0f);
  EXPECT_EQ(half_to_float(0xc000), -2.0f);
  EXPECT_EQ(half_to_float(0x7bff), 65504.0f);
  EXPECT_EQ(half_to_float(0x0400), 0x1p-14f);  // smallest normal
  EXPECT_EQ(half_to_float(0x0001), 0x1p-24f);  // smallest subnormal
  EXPECT_EQ(half_to_float(0x83ff), -1023 * 0x1p-24f);
  EXPECT_EQ(half_to_float(0x3555), 0x1.554p-2f);  // ~1/3
  EXPECT_TRUE(std::signbit(half_to_float(0x8000)) && half_to_float(0x8000) == 0.0f);
  EXPECT_EQ(half_to_float(0x7c00), INFINITY);
  EXPECT_EQ(half_to_float(0xfc00), -INFINITY);
  EXPECT_TRUE(std::isnan(half_to_float(0x7e00)));
  EXPECT_TRUE(std::isnan(half_to_float(0xfd01)));
}

// The compiler's own half type: GCC 12's C++ has _Float16 on x86-64 but not on arm64, where
// the ACLE's __fp16 (IEEE binary16, converted by the FPU's fcvt) is the one.
#if defined(__aarch64__)
#define DFGAP_COMPILER_HALF __fp16
#elif defined(__FLT16_MAX__)
#define DFGAP_COMPILER_HALF _Float16
#endif

#ifdef DFGAP_COMPILER_HALF
// Every half against the compiler's own conversion.
TEST(HalfToFloat, EveryHalfMatchesTheCompilersConversion) {
  for (uint32_t h = 0; h <= 0xffff; ++h) {
    DFGAP_COMPILER_HALF f16;
    const auto bits = static_cast<uint16_t>(h);
    std::memcpy(&f16, &bits, 2);
    const float want = static_cast<float>(f16);
    const float got = half_to_float(bits);
    if (std::isnan(want)) {
      EXPECT_TRUE(std::isnan(got)) << h;
    } else {
      EXPECT_EQ(std::bit_cast<uint32_t>(got), std::bit_cast<uint32_t>(want)) << h;
    }
  }
}
#endif

TEST(WeightLayout, OihwBecomesOhwi) {
  const Shape oihw{3, 2, 2, 4};
  std::vector<int32_t> src(static_cast<size_t>(oihw.elements()));
  const auto code = [](int64_t o, int64_t i, int64_t h, int64_t w) {
    return static_cast<int32_t>(o * 1000 + i * 100 + h * 10 + w);
  };
  for (int64_t o = 0, k = 0; o < 3; ++o)
    for (int64_t i = 0; i < 2; ++i)
      for (int64_t h = 0; h < 2; ++h)
        for (int64_t w = 0; w < 4; ++w) src[static_cast<size_t>(k++)] = code(o, i, h, w);
  std::vector<int32_t> dst(src.size(), -1);
  oihw_to_ohwi(src.data(), dst.data(), oihw, sizeof(int32_t));
  EXPECT_EQ(ohwi_shape(oihw), (Shape{3, 2, 4, 2}));
  for (int64_t o = 0, k = 0; o < 3; ++o)
    for (int64_t h = 0; h < 2; ++h)
      for (int64_t w = 0; w < 4; ++w)
        for (int64_t i = 0; i < 2; ++i) EXPECT_EQ(dst[static_cast<size_t>(k++)], code(o, i, h, w));
  EXPECT_EQ(ohwi_axis(0), 0);
  EXPECT_EQ(ohwi_axis(1), 3);
  EXPECT_EQ(ohwi_axis(2), 1);
  EXPECT_EQ(ohwi_axis(3), 2);
}

class WeightBlockSeeds : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = temp_path("weights");
    ASSERT_EQ(run_python("tests/fuzz/make_seeds.py", {dir_.string()}), 0);
  }
  void TearDown() override { fs::remove_all(dir_); }
  ModelFile open(const std::string& name) {
    auto m = ModelFile::open((dir_ / name).string());
    EXPECT_TRUE(m) << m.error().message;
    return std::move(m).value();
  }
  fs::path dir_;
};

TEST_F(WeightBlockSeeds, HalvesBecomeFloatsAndNamedConvWeightsOhwi) {
  ModelFile file = open("both.dfgm");
  const TensorEntry* conv = file.find("seg.conv.weight");
  ASSERT_NE(conv, nullptr);
  ASSERT_EQ(conv->dtype, DType::kF16);
  std::vector<float> oihw(6);
  for (size_t k = 0; k < 6; ++k) {
    uint16_t h;
    std::memcpy(&h, file.data(*conv) + 2 * k, 2);
    oihw[k] = half_to_float(h);
  }
  const std::byte* bias_in_file = file.data(*file.find("seg.conv.bias"));
  const std::vector<std::string> convs{"seg.conv.weight", "seg.qconv.weight"};
  auto block = WeightBlock::load(std::move(file), convs);
  ASSERT_TRUE(block) << block.error().message;
  WeightBlock moved = std::move(block).value();  // views survive a move

  auto w = moved.tensor("seg.conv.weight");
  ASSERT_TRUE(w);
  EXPECT_EQ(w->dtype, DType::kF32);
  EXPECT_EQ(w->shape, (Shape{2, 1, 1, 3}));
  EXPECT_EQ(reinterpret_cast<uintptr_t>(w->data) % 64, 0u);
  for (int o = 0; o < 2; ++o)
    for (int i = 0; i < 3; ++i) EXPECT_EQ(w->as<const float>()[o * 3 + i], oihw[static_cast<size_t>(o * 3 + i)]);

  auto b = moved.tensor("seg.conv.bias");  // f32: in place, in the mapping
  ASSERT_TRUE(b);
  EXPECT_EQ(b->data, bias_in_file);

  // int8 per channel along I (OIHW axis 1) -> OHWI axis 3, values moved with it.
  auto q = moved.tensor("seg.qconv.weight");
  ASSERT_TRUE(q);
  EXPECT_EQ(q->dtype, DType::kI8);
  EXPECT_EQ(q->shape, (Shape{2, 1, 2, 3}));
  EXPECT_EQ(q->quant.axis, 3);
  ASSERT_NE(q->quant.channel_scales, nullptr);
  EXPECT_EQ(q->quant.channel_scales[2], 0.3f);
  const auto* qv = q->as<const int8_t>();
  for (int o = 0; o < 2; ++o)
    for (int w2 = 0; w2 < 2; ++w2)
      for (int i = 0; i < 3; ++i)  // source: arange(-6, 6) in OIHW (2, 3, 1, 2)
        EXPECT_EQ(qv[(o * 2 + w2) * 3 + i], -6 + (o * 3 + i) * 2 + w2);

  auto u = moved.tensor("pose.u");
  ASSERT_TRUE(u);
  EXPECT_EQ(u->quant.zero_point, 3);
  EXPECT_EQ(moved.owned_bytes(), 128u);  // two 64-byte slots: 24 B of f32 conv, 12 B of int8 conv
  EXPECT_FALSE(moved.tensor("seg.nope"));
}

TEST_F(WeightBlockSeeds, ConvNamesAreChecked) {
  const std::vector<std::string> missing{"seg.nope"};
  auto a = WeightBlock::load(open("both.dfgm"), missing);
  ASSERT_FALSE(a);
  EXPECT_EQ(a.error().message, (dir_ / "both.dfgm").string() + ": conv weight 'seg.nope' is not in the file");
  const std::vector<std::string> flat{"seg.conv.bias"};
  auto b = WeightBlock::load(open("both.dfgm"), flat);
  ASSERT_FALSE(b);
  EXPECT_EQ(b.error().message,
            (dir_ / "both.dfgm").string() + ": conv weight 'seg.conv.bias' has 1 dimensions, not 4 (O, I, H, W)");
  // Asymmetric per-channel quantization cannot be handed to the kernels: refused at load.
  auto c = WeightBlock::load(open("tiny.dfgm"));
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("per-channel zero point 1 is -1"), std::string::npos);
}

// The shipped f16 model: every tensor converted, and its values sum as numpy's do.
TEST(WeightBlock, TheShippedModelConvertsToWhatNumpyReads) {
  const std::string path = test_scripts::source_dir() + "/model/weights/dfgap-edge.dfgap";
  auto file = ModelFile::open(path);
  ASSERT_TRUE(file) << file.error().message;
  const auto table = python_table(path);
  auto block = WeightBlock::load(std::move(file).value());
  ASSERT_TRUE(block) << block.error().message;
  size_t rows = 0, halves = 0;
  for (const auto& f : table) {
    ++rows;
    ASSERT_EQ(f.size(), 6u);
    auto t = block->tensor(f[0]);
    ASSERT_TRUE(t) << t.error().message;
    if (f[1] != "f16" && f[1] != "f32") continue;
    halves += f[1] == "f16";
    EXPECT_EQ(t->dtype, DType::kF32);
    double sum = 0, magnitude = 0;
    for (int64_t k = 0; k < t->shape.elements(); ++k) {
      sum += t->as<const float>()[k];
      magnitude += std::fabs(t->as<const float>()[k]);
    }
    EXPECT_NEAR(sum, std::stod(f[5]), 1e-12 * magnitude + 1e-30) << f[0];
  }
  EXPECT_EQ(rows, block->file().entries().size());
  EXPECT_GT(halves, 100u);
  EXPECT_GT(block->owned_bytes(), 2 * 6000000u);
}

}  // namespace
}  // namespace dfgap::engine
