#include "model/engine/detect/mask_head.h"

#include <vector>

#include <gtest/gtest.h>

#include "model/engine/detect/test_fixture.h"

namespace dfgap::engine::detect {
namespace {

using testing::Fixture;

// MaskRCNNPredictor's conv5_mask + ReLU (8 -> 6 channels, 7 x 7 -> 14 x 14, 2 RoIs) and
// maskrcnn_inference's label selection and sigmoid (10 classes, 14 x 14 masks).
TEST(DetectMaskHead, DeconvMatchesConvTranspose2d) {
  Fixture fx("mask_head");
  const int n = 2, cin = 8, cout = 6, s = 7;
  std::vector<float> weight(static_cast<size_t>(cout * 4 * cin));
  deconv_weight_from_torch(fx.f("weight").data(), cin, cout, weight.data());
  const std::vector<float> x = fx.f("x"), y = fx.f("y"), bias = fx.f("bias");
  const size_t in_per = static_cast<size_t>(cin) * s * s, out_per = static_cast<size_t>(cout) * 4 * s * s;
  for (int i = 0; i < n; ++i) {
    const std::vector<float> in = testing::chw_to_hwc({x.begin() + i * in_per, x.begin() + (i + 1) * in_per},
                                                      cin, s, s);
    std::vector<float> out(out_per);
    deconv2x2_relu(in.data(), s, s, cin, weight.data(), bias.data(), cout, out.data());
    testing::expect_near_all(out, testing::chw_to_hwc({y.begin() + i * out_per, y.begin() + (i + 1) * out_per},
                                                      cout, 2 * s, 2 * s),
                             1e-5f, 1e-5f, "deconv " + std::to_string(i));
  }
}

TEST(DetectMaskHead, ProbabilitiesMatchMaskrcnnInference) {
  Fixture fx("mask_head");
  const std::vector<float> logits = fx.f("logits"), probs = fx.f("probs");
  const std::vector<int32_t> labels = fx.ints("labels");
  const size_t per = 10 * 14 * 14;
  for (size_t i = 0; i < labels.size(); ++i) {
    const std::vector<float> hwc = testing::chw_to_hwc({logits.begin() + i * per, logits.begin() + (i + 1) * per},
                                                       10, 14, 14);
    std::vector<float> out(14 * 14);
    mask_probabilities(hwc.data(), 14, 10, labels[i], out.data());
    testing::expect_near_all(out, {probs.begin() + i * 196, probs.begin() + (i + 1) * 196}, 1e-6f, 1e-7f,
                             "probs " + std::to_string(i));
  }
}

}  // namespace
}  // namespace dfgap::engine::detect
