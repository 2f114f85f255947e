#include "model/engine/detect/roi_align.h"

#include <vector>

#include <gtest/gtest.h>

#include "model/engine/detect/test_fixture.h"

namespace dfgap::engine::detect {
namespace {

using testing::Fixture;

// (N, C, P, P) torch output -> (N, P, P, C) as roi_align writes it.
std::vector<float> rois_to_nhwc(const std::vector<float>& nchw, int n, int c, int p) {
  std::vector<float> out;
  const size_t per = static_cast<size_t>(c) * p * p;
  for (int i = 0; i < n; ++i) {
    const std::vector<float> one(nchw.begin() + static_cast<ptrdiff_t>(i * per),
                                 nchw.begin() + static_cast<ptrdiff_t>((i + 1) * per));
    const std::vector<float> hwc = testing::chw_to_hwc(one, c, p, p);
    out.insert(out.end(), hwc.begin(), hwc.end());
  }
  return out;
}

// torchvision.ops.roi_align(aligned=False) at scale 1/4, sampling ratio 2 and adaptive (-1),
// over boxes inside, across, wholly outside and past the far edge of the map, one of zero width.
TEST(DetectRoiAlign, MatchesTorchvision) {
  Fixture fx("roi_align");
  const std::vector<float> feature = testing::chw_to_hwc(fx.f("feature"), 5, 12, 16);
  const std::vector<Box> boxes = fx.boxes("boxes");
  const FeatureMap map{feature.data(), 12, 16, 5, 0.25f};
  for (int sr : {2, -1}) {
    std::vector<float> out(boxes.size() * 7 * 7 * 5);
    for (size_t i = 0; i < boxes.size(); ++i) roi_align(map, boxes[i], 7, sr, &out[i * 7 * 7 * 5]);
    const std::vector<float> want = rois_to_nhwc(fx.f("out_sr" + std::to_string(sr)),
                                                 static_cast<int>(boxes.size()), 5, 7);
    testing::expect_near_all(out, want, 1e-5f, 1e-5f, "sampling ratio " + std::to_string(sr));
  }
}

// MultiScaleRoIAlign(["p2", "p3", "p4"], 7, 2) as seg_net.py composes it, on a 64 px image.
TEST(DetectRoiAlign, MultiScaleMatchesMultiScaleRoIAlign) {
  Fixture fx("roi_align");
  const std::vector<Box> boxes = fx.boxes("multi_boxes");
  std::vector<std::vector<float>> maps;
  std::vector<FeatureMap> levels;
  for (int l = 0; l < 3; ++l) {
    const int size = 16 >> l;
    maps.push_back(testing::chw_to_hwc(fx.f("multi_p" + std::to_string(l + 2)), 3, size, size));
  }
  for (int l = 0; l < 3; ++l)
    levels.push_back({maps[static_cast<size_t>(l)].data(), 16 >> l, 16 >> l, 3, 1.0f / static_cast<float>(4 << l)});
  std::vector<float> out(boxes.size() * 7 * 7 * 3);
  multiscale_roi_align(levels, boxes, 7, 2, out.data());
  testing::expect_near_all(out, rois_to_nhwc(fx.f("multi_out"), static_cast<int>(boxes.size()), 3, 7),
                           1e-5f, 1e-5f, "multi-scale");
  std::vector<int32_t> got;
  for (const Box& b : boxes) got.push_back(roi_level(b, 2, 4));
  EXPECT_EQ(got, fx.ints("multi_levels"));
}

// LevelMapper at the box sides where the level changes (56, 112, 224 px and past 448).
TEST(DetectRoiAlign, LevelMapperBoundaries) {
  Fixture fx("roi_align");
  std::vector<int32_t> got;
  for (const Box& b : fx.boxes("level_boxes")) got.push_back(roi_level(b, 2, 4));
  EXPECT_EQ(got, fx.ints("level_levels"));
  EXPECT_EQ(roi_level(Box{5, 5, 5, 5}, 2, 4), 0);  // zero area: the finest level
}

}  // namespace
}  // namespace dfgap::engine::detect
