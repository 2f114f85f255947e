#include "model/engine/detect/keypoint_sample.h"

#include <vector>

#include <gtest/gtest.h>

#include "model/engine/detect/test_fixture.h"

namespace dfgap::engine::detect {
namespace {

using testing::Fixture;

// losses.sample_map (grid_sample, bilinear, zeros, align_corners=False) on an 8 x 8 x 6 patch
// map at 40 points, some outside [0, 1], the corners and the centre among them.
TEST(DetectKeypointSample, MatchesSampleMap) {
  Fixture fx("sample");
  const std::vector<float> map = testing::chw_to_hwc(fx.f("patches"), 6, 8, 8);
  const std::vector<float> points = fx.f("points");
  std::vector<float> out(40 * 6);
  sample_map(map.data(), 8, 8, 6, points.data(), 40, out.data());
  testing::expect_near_all(out, fx.f("samples"), 1e-5f, 1e-6f, "samples");
}

TEST(DetectKeypointSample, FarOutsideIsZero) {
  const std::vector<float> map(4 * 4 * 2, 1.0f);
  const float points[4] = {-1.0f, 0.5f, 0.5f, 3.0f};
  float out[4] = {7, 7, 7, 7};
  sample_map(map.data(), 4, 4, 2, points, 2, out);
  for (float v : out) EXPECT_EQ(v, 0.0f);
}

}  // namespace
}  // namespace dfgap::engine::detect
