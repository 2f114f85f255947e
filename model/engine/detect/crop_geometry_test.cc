#include "model/engine/detect/crop_geometry.h"

#include <vector>

#include <gtest/gtest.h>

#include "model/engine/detect/test_fixture.h"

namespace dfgap::engine::detect {
namespace {

using testing::Fixture;

// crop.crop_to_plane and crop.lift_translation for 16 keypoints and 8 translations of one crop.
TEST(DetectCropGeometry, MatchesCropPy) {
  Fixture fx("crop_geometry");
  const std::vector<float> gv = fx.f("geometry");
  const std::array<float, 4> g{gv[0], gv[1], gv[2], gv[3]};
  const std::vector<float> kp = fx.f("keypoints"), trans = fx.f("trans");
  std::vector<float> plane(kp.size());
  crop_to_plane(kp.data(), 16, g, plane.data());
  testing::expect_near_all(plane, fx.f("plane"), 1e-6f, 1e-7f, "plane");
  std::vector<float> t;
  for (size_t i = 0; i < 8; ++i) {
    const std::array<float, 3> ti = lift_translation(&trans[3 * i], g, 4.0f);
    t.insert(t.end(), ti.begin(), ti.end());
  }
  testing::expect_near_all(t, fx.f("t"), 1e-6f, 1e-7f, "t");
}

}  // namespace
}  // namespace dfgap::engine::detect
