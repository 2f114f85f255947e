#include "model/engine/detect/part_crop.h"

#include <vector>

#include <gtest/gtest.h>

#include "model/engine/detect/crop_geometry.h"
#include "model/engine/detect/paste_mask.h"
#include "model/engine/detect/test_fixture.h"

namespace dfgap::engine::detect {
namespace {

using testing::Fixture;

// crop.mask_box / crop_part / CropBox.geometry (edge config: context 1.3, gain 0.3) on a
// 40 x 56 view, size 24: an ellipse, a corner part whose crop leaves the image, one pixel.
TEST(DetectPartCrop, MatchesCropPy) {
  Fixture fx("crop");
  const int h = 40, w = 56, size = 24;
  const std::vector<uint8_t> rgb = fx.u8("rgb"), masks = fx.u8("masks");
  const std::vector<float> k = fx.f("K");
  std::vector<uint8_t> scratch(4 * size * size);
  std::vector<float> out(3 * size * size);
  for (int i = 0; i < 3; ++i) {
    std::vector<uint8_t> mask(masks.begin() + i * h * w, masks.begin() + (i + 1) * h * w);
    for (uint8_t& v : mask) v = v ? kMaskInside : 0;
    CropBox box;
    ASSERT_TRUE(mask_box(mask.data(), h, w, 1.3, &box));
    const std::vector<float> want_box = fx.f("box" + std::to_string(i));
    EXPECT_FLOAT_EQ(static_cast<float>(box.u), want_box[0]);
    EXPECT_FLOAT_EQ(static_cast<float>(box.v), want_box[1]);
    EXPECT_FLOAT_EQ(static_cast<float>(box.side), want_box[2]);
    const std::array<float, 4> g = crop_geometry(box, k[0], k[1], k[2], k[3]);
    testing::expect_near_all({g.begin(), g.end()}, fx.f("geometry" + std::to_string(i)), 1e-6f, 0.0f, "geometry");
    crop_part(rgb.data(), mask.data(), h, w, box, size, 0.3, scratch.data(), out.data());
    testing::expect_near_all(out, testing::chw_to_hwc(fx.f("crop" + std::to_string(i)), 3, size, size), 1e-5f,
                             1e-5f, "crop " + std::to_string(i));
  }
}

// pose.min_crop_side, as crop.mask_box(mask, context, min_side): a small part keeps its context.
TEST(DetectPartCrop, MinimumSideWidensTheCropOfASmallPart) {
  std::vector<uint8_t> mask(100 * 100, 0);
  for (int y = 50; y < 54; ++y)
    for (int x = 50; x < 54; ++x) mask[static_cast<size_t>(y * 100 + x)] = kMaskInside;
  CropBox box;
  ASSERT_TRUE(mask_box(mask.data(), 100, 100, 1.3, &box));
  EXPECT_DOUBLE_EQ(box.side, kMinCropSide);
  ASSERT_TRUE(mask_box(mask.data(), 100, 100, 1.3, &box, 40.0));
  EXPECT_DOUBLE_EQ(box.side, 40.0);
  EXPECT_DOUBLE_EQ(box.u, 51.5);
}

TEST(DetectPartCrop, EmptyMaskHasNoBox) {
  const std::vector<uint8_t> mask(8 * 8, 0);
  CropBox box;
  EXPECT_FALSE(mask_box(mask.data(), 8, 8, 1.3, &box));
}

}  // namespace
}  // namespace dfgap::engine::detect
