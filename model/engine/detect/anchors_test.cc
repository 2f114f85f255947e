#include "model/engine/detect/anchors.h"

#include <vector>

#include <gtest/gtest.h>

#include "model/engine/detect/test_fixture.h"

namespace dfgap::engine::detect {
namespace {

using testing::Fixture;

// The edge config's AnchorGenerator on a 64 px image: 4 levels, 2 sizes x 3 ratios each.
TEST(DetectAnchors, MatchTorchvisionAnchorGenerator) {
  Fixture fx("anchors");
  const std::vector<float> sizes = fx.f("sizes"), ratios = fx.f("ratios");
  const int image = static_cast<int>(fx.f("image_size")[0]);
  std::vector<Box> all;
  for (int level = 0; level < 4; ++level) {
    std::vector<Box> cell(6);
    ASSERT_EQ(cell_anchors({&sizes[2 * static_cast<size_t>(level)], 2}, ratios, cell), 6);
    const int grid = image >> (level + 2);
    std::vector<Box> shifted(static_cast<size_t>(grid * grid) * 6);
    ASSERT_EQ(grid_anchors(cell, grid, grid, image / grid, image / grid, shifted),
              static_cast<int>(shifted.size()));
    all.insert(all.end(), shifted.begin(), shifted.end());
  }
  testing::expect_near_all(testing::flatten(all), fx.f("anchors"), 0.0f, 0.0f, "anchors");
}

TEST(DetectAnchors, RefuseTooSmallOutputs) {
  const std::vector<float> sizes{16, 24}, ratios{0.5f, 1.0f, 2.0f};
  std::vector<Box> cell(5);
  EXPECT_EQ(cell_anchors(sizes, ratios, cell), 0);
  cell.resize(6);
  ASSERT_EQ(cell_anchors(sizes, ratios, cell), 6);
  std::vector<Box> out(6 * 4 - 1);
  EXPECT_EQ(grid_anchors(cell, 2, 2, 4, 4, out), 0);
  EXPECT_EQ(grid_anchors(cell, 0, 2, 4, 4, out), 0);  // an empty grid: no anchors
}

}  // namespace
}  // namespace dfgap::engine::detect
