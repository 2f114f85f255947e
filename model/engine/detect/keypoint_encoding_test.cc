#include "model/engine/detect/keypoint_encoding.h"

#include <vector>

#include <gtest/gtest.h>

#include "model/engine/detect/test_fixture.h"

namespace dfgap::engine::detect {
namespace {

using testing::Fixture;

// encoding.spherical_coordinates, rbf (the edge config's 16 centres over [0, 10], sigma 1) and
// real_spherical_harmonics at 60 points, on and near the optical axis (the pole guard), at
// the origin and at phi = pi among them.
TEST(DetectKeypointEncoding, MatchesEncodingPy) {
  Fixture fx("encoding");
  const std::vector<float> points = fx.f("points"), range = fx.f("rbf_range");
  const float sigma = fx.f("rbf_sigma")[0];
  std::vector<float> centers(16);
  rbf_centers(range[0], range[1], 16, centers.data());
  std::vector<float> rho, theta, phi, rbfs(60 * 16), sh(60 * kNumSh);
  for (size_t i = 0; i < 60; ++i) {
    const Spherical s = spherical_coordinates(&points[3 * i]);
    rho.push_back(s.rho);
    theta.push_back(s.theta);
    phi.push_back(s.phi);
    rbf(s.rho, centers.data(), 16, sigma, &rbfs[16 * i]);
    real_spherical_harmonics(s.theta, s.phi, &sh[kNumSh * i]);
  }
  testing::expect_near_all(rho, fx.f("rho"), 1e-6f, 0.0f, "rho");
  testing::expect_near_all(theta, fx.f("theta"), 1e-6f, 1e-6f, "theta");
  testing::expect_near_all(phi, fx.f("phi"), 1e-6f, 1e-6f, "phi");
  testing::expect_near_all(rbfs, fx.f("rbf"), 1e-5f, 1e-7f, "rbf");
  testing::expect_near_all(sh, fx.f("sh"), 1e-5f, 1e-5f, "sh");
}

TEST(DetectKeypointEncoding, CentersAreTorchLinspace) {
  std::vector<float> c(16);
  rbf_centers(0.0f, 10.0f, 16, c.data());
  EXPECT_EQ(c.front(), 0.0f);
  EXPECT_EQ(c.back(), 10.0f);
  EXPECT_FLOAT_EQ(c[3], 2.0f);
}

}  // namespace
}  // namespace dfgap::engine::detect
