#include "dataset/synth/articulation.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "dataset/synth/parts.h"

namespace dfgap::synth {
namespace {

using V = Eigen::Vector3d;

void expect_rotation(const Eigen::Matrix3d& R) {
  EXPECT_NEAR((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
  EXPECT_NEAR(R.determinant(), 1, 1e-12);
}

TEST(CanonicalFrames, DoorFollowsGAPartNet) {
  // A door on the front (normal -x) hinged on its left edge (y = +0.3) as the viewer sees it.
  const Eigen::Matrix3d F = hinge_frame(V::UnitZ(), V(-1, 0, 0), V(-0.5, 0.3, 0.5), V(-0.5, 0, 0.5));
  expect_rotation(F);
  EXPECT_TRUE(F.col(2).isApprox(V(-1, 0, 0)));  // +z front normal
  EXPECT_TRUE(F.col(1).isApprox(V(0, -1, 0)));  // +y hinge -> free edge
  EXPECT_NEAR(std::abs(F.col(0).z()), 1, 1e-12);  // +x along the hinge
}

TEST(CanonicalFrames, DrawerButtonSliderLidHandle) {
  const Eigen::Matrix3d D = drawer_frame(V(-1, 0, 0));
  expect_rotation(D);
  EXPECT_TRUE(D.col(2).isApprox(V::UnitZ()));
  EXPECT_TRUE(D.col(1).isApprox(V::UnitZ().cross(V(-1, 0, 0))));
  const Eigen::Matrix3d B = button_frame(V(-1, 0, 0));
  expect_rotation(B);
  EXPECT_TRUE(B.col(1).isApprox(V(0, 0, -1)));  // +y world-down
  const Eigen::Matrix3d Bup = button_frame(V::UnitZ());
  expect_rotation(Bup);
  EXPECT_TRUE(Bup.col(1).isApprox(V::UnitY()));
  const Eigen::Matrix3d L = slider_lid_frame(V::UnitZ());
  expect_rotation(L);
  EXPECT_TRUE(L.col(1).isApprox(V::UnitZ().cross(V(-1, 0, 0))));
  const Eigen::Matrix3d H = line_handle_frame(V(-1, 0, 0), V(0, 0, 1));
  expect_rotation(H);
  EXPECT_TRUE(H.col(0).isApprox(V::UnitZ()));
  expect_rotation(hinge_handle_frame(V::UnitY(), V::UnitZ()));
}

TEST(Articulation, OpeningADoorSwingsItsFreeEdgeForwardAndCarriesItsHandle) {
  ArticulatedObject o;
  Rng rng(3);
  Palette pal = make_palette(o, rng);
  const int door = add_hinged_panel(o, 0, PartClass::kHingeDoor, V(-0.51, 0, 0.5), V(0.02, 0.6, 1.0),
                                    V(-0.52, 0.3, 0.5), V::UnitZ(), V(-1, 0, 0), std::numbers::pi / 2, pal.panel);
  const int handle = add_line_handle(o, door, V(-0.52, -0.25, 0.5), V(-1, 0, 0), V::UnitZ(), 0.3, 0.02, pal.handle, true);
  std::vector<double> q(o.links.size(), 0.0);
  q[door] = std::numbers::pi / 2;
  const auto T = link_poses(o, q);
  // The free edge (y = -0.3) ends up in front of the hinge, towards -x.
  const V free_edge = T[door] * V(-0.52, -0.3, 0.5);
  EXPECT_NEAR(free_edge.x(), -0.52 - 0.6, 1e-9);
  EXPECT_NEAR(free_edge.y(), 0.3, 1e-9);
  EXPECT_TRUE(T[handle].isApprox(T[door]));
  // The door's +z (its outer face) now faces away from the cabinet, to the viewer's left (+y).
  EXPECT_TRUE((T[door].rotation() * o.links[door].canonical.col(2)).isApprox(V(0, 1, 0)));
}

TEST(Articulation, NormalizeCentresAndScales) {
  ArticulatedObject o;
  o.add(0, make_box(V(1, 1, 1), V(2, 2, 2), 0));
  Joint j;
  j.type = JointType::kPrismatic;
  j.axis = V::UnitX();
  j.upper = 1.0;
  o.add_link("drawer", 0, j);
  o.normalize(std::sqrt(3.0));  // diagonal 2*sqrt(3) -> sqrt(3): scale 0.5
  for (const auto& p : o.links[0].mesh.positions) EXPECT_NEAR(std::abs(p.x()), 0.5, 1e-6);
  EXPECT_NEAR(o.links[1].joint.upper, 0.5, 1e-6);  // positions are float
}

}  // namespace
}  // namespace dfgap::synth
