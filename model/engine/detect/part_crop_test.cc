#include "model/engine/detect/part_crop.h"

#include <algorithm>
#include <random>
#include <utility>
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

// The row-skipping scan against every pixel visited: random rectangles and specks on views whose
// width is and is not a multiple of 8, a part on the first or last row and column among them.
TEST(DetectPartCrop, MaskBoxFindsTheExtremePixels) {
  std::mt19937 rng(7);
  for (const auto& [h, w] : {std::pair{48, 64}, std::pair{37, 61}, std::pair{1, 9}}) {
    for (int trial = 0; trial < 200; ++trial) {
      std::vector<uint8_t> mask(static_cast<size_t>(h * w), 0);
      const int specks = 1 + static_cast<int>(rng() % 4);
      for (int k = 0; k < specks; ++k) {
        const int y = static_cast<int>(rng() % static_cast<unsigned>(h)), x = static_cast<int>(rng() % static_cast<unsigned>(w));
        const int y2 = std::min(h, y + 1 + static_cast<int>(rng() % 5)), x2 = std::min(w, x + 1 + static_cast<int>(rng() % 9));
        for (int yy = y; yy < y2; ++yy)
          for (int xx = x; xx < x2; ++xx) mask[static_cast<size_t>(yy * w + xx)] = kMaskInside;
      }
      int x0 = w, x1 = -1, y0 = h, y1 = -1;
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          if (mask[static_cast<size_t>(y * w + x)]) x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
      CropBox box;
      ASSERT_TRUE(mask_box(mask.data(), h, w, 1.0, &box, 0.0));
      EXPECT_DOUBLE_EQ(box.u, (x0 + x1) / 2.0) << h << "x" << w << " trial " << trial;
      EXPECT_DOUBLE_EQ(box.v, (y0 + y1) / 2.0) << h << "x" << w << " trial " << trial;
      EXPECT_DOUBLE_EQ(box.side, std::max(x1 - x0 + 1, y1 - y0 + 1)) << h << "x" << w << " trial " << trial;
    }
  }
}

TEST(DetectPartCrop, EmptyMaskHasNoBox) {
  const std::vector<uint8_t> mask(8 * 8, 0);
  CropBox box;
  EXPECT_FALSE(mask_box(mask.data(), 8, 8, 1.3, &box));
}

}  // namespace
}  // namespace dfgap::engine::detect
