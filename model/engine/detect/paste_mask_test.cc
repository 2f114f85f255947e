#include "model/engine/detect/paste_mask.h"

#include <algorithm>
#include <vector>

#include <gtest/gtest.h>

#include "model/engine/detect/test_fixture.h"

namespace dfgap::engine::detect {
namespace {

using testing::Fixture;

// paste_masks_in_image then > 0.5, for 28 x 28 masks in a 48 x 64 image: boxes over the
// corner, of zero width, larger than the image and sub-pixel among them.
TEST(DetectPasteMask, MatchesPasteMasksInImage) {
  Fixture fx("paste");
  const std::vector<float> masks = fx.f("masks"), binary = fx.f("binary");
  const std::vector<Box> boxes = fx.boxes("boxes");
  const int h = 48, w = 64;
  std::vector<uint8_t> out(static_cast<size_t>(h * w));
  for (size_t i = 0; i < boxes.size(); ++i) {
    const bool any = paste_mask(&masks[i * 28 * 28], 28, boxes[i], h, w, 0.5f, out.data());
    EXPECT_EQ(any, std::find(out.begin(), out.end(), kMaskInside) != out.end()) << "mask " << i;
    int inter = 0, uni = 0, differ = 0;
    for (size_t p = 0; p < out.size(); ++p) {
      const bool a = out[p] == kMaskInside, b = binary[i * out.size() + p] > 0.5f;
      EXPECT_TRUE(out[p] == 0 || out[p] == kMaskInside);
      inter += a && b;
      uni += a || b;
      differ += a != b;
    }
    const double iou = uni ? static_cast<double>(inter) / uni : 1.0;
    EXPECT_GE(iou, 0.999) << "mask " << i;
    EXPECT_EQ(differ, 0) << "mask " << i;  // the same float32 expressions: no pixel differs
  }
}

TEST(DetectPasteMask, BoxOutsideTheImageIsEmpty) {
  const std::vector<float> mask(28 * 28, 1.0f);
  std::vector<uint8_t> out(32 * 32, 7);
  EXPECT_FALSE(paste_mask(mask.data(), 28, Box{-40, -40, -20, -25}, 32, 32, 0.5f, out.data()));
  for (uint8_t v : out) ASSERT_EQ(v, 0);
  EXPECT_FALSE(paste_mask(mask.data(), 28, Box{40, 40, 60, 60}, 32, 32, 0.5f, out.data()));
  for (uint8_t v : out) ASSERT_EQ(v, 0);
}

TEST(DetectPasteMask, FullMaskFillsItsBox) {
  const std::vector<float> mask(28 * 28, 1.0f);
  std::vector<uint8_t> out(32 * 32);
  EXPECT_TRUE(paste_mask(mask.data(), 28, Box{4, 6, 20, 14}, 32, 32, 0.5f, out.data()));
  EXPECT_EQ(out[10 * 32 + 12], kMaskInside);
  EXPECT_EQ(out[2 * 32 + 2], 0);
  EXPECT_EQ(out[10 * 32 + 25], 0);
}

// A box wider than the column tiles (256): a mask rising along x crosses the threshold once on
// every row, at the same column, and one rising along y gives rows that are all in or all out.
TEST(DetectPasteMask, WideBoxesAcrossColumnTiles) {
  const int m = 28, h = 50, w = 700;
  std::vector<float> along_x(m * m), along_y(m * m);
  for (int r = 0; r < m; ++r)
    for (int c = 0; c < m; ++c) {
      along_x[static_cast<size_t>(r * m + c)] = static_cast<float>(c) / (m - 1);
      along_y[static_cast<size_t>(r * m + c)] = static_cast<float>(r) / (m - 1);
    }
  std::vector<uint8_t> out(static_cast<size_t>(h * w));
  const Box box{20, 5, 660, 45};
  ASSERT_TRUE(paste_mask(along_x.data(), m, box, h, w, 0.5f, out.data()));
  int first_edge = -1;
  for (int y = 10; y < 40; ++y) {
    int edges = 0, edge = -1;
    for (int x = 1; x < w; ++x)
      if (out[static_cast<size_t>(y * w + x)] == kMaskInside && out[static_cast<size_t>(y * w + x - 1)] == 0) ++edges, edge = x;
    EXPECT_EQ(edges, 1) << "row " << y;
    if (first_edge < 0) first_edge = edge;
    EXPECT_EQ(edge, first_edge) << "row " << y;
  }
  EXPECT_NEAR(first_edge, 340, 12);  // the box's middle
  ASSERT_TRUE(paste_mask(along_y.data(), m, box, h, w, 0.5f, out.data()));
  for (int y = 0; y < h; ++y) {
    const uint8_t v = out[static_cast<size_t>(y * w + 60)];
    for (int x = 60; x < 620; ++x) ASSERT_EQ(out[static_cast<size_t>(y * w + x)], v) << "row " << y << " column " << x;
  }
}

TEST(DetectPasteMask, BoxToView) {
  const Box b = box_to_view(Box{10, 20, 30, 40}, 256, 480, 640);
  EXPECT_FLOAT_EQ(b.x1, 25.0f);
  EXPECT_FLOAT_EQ(b.y1, 37.5f);
  EXPECT_FLOAT_EQ(b.x2, 75.0f);
  EXPECT_FLOAT_EQ(b.y2, 75.0f);
}

}  // namespace
}  // namespace dfgap::engine::detect
