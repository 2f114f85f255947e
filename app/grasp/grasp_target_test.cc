#include "app/grasp/grasp_target.h"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

namespace dfgap {
namespace {

constexpr double kEps = 1e-12;
using V = Eigen::Vector3d;

void expect_near(const V& got, const V& want, const char* what) {
  EXPECT_LT((got - want).norm(), 1e-9) << what << ": got " << got.transpose() << ", want " << want.transpose();
}
void expect_rotation(const Eigen::Quaterniond& q, const Eigen::Matrix3d& want) {
  EXPECT_LT((q.toRotationMatrix() - want).norm(), 1e-9) << "got\n" << q.toRotationMatrix() << "\nwant\n" << want;
  EXPECT_GE(q.w(), 0);
}
Eigen::Matrix3d columns(const V& x, const V& y, const V& z) {
  Eigen::Matrix3d m;
  m << x, y, z;
  return m;
}

// Hand-computed cases: each part faces the camera (OpenCV frame: x right, y down, z forward).
// A fixed handle seen from the front: part z (outward) = -camera z, part x along camera x.
const Eigen::Matrix3d kFacing = columns({1, 0, 0}, {0, -1, 0}, {0, 0, -1});

TEST(GraspTarget, FixedAndHingeHandlesArePulledOutward) {
  for (PartClass c : {PartClass::kLineFixedHandle, PartClass::kRoundFixedHandle, PartClass::kHingeHandle}) {
    SCOPED_TRACE(std::string(part_class_name(c)));
    const GraspTarget g = grasp_target({c, kFacing, {0.05, -0.1, 0.6}, std::nullopt}, GraspConfig{});
    EXPECT_EQ(g.motion, Motion::kPullLinear);
    expect_near(g.grasp, {0.05, -0.1, 0.6}, "grasp: the bar's centre");
    expect_near(g.pre_grasp, {0.05, -0.1, 0.5}, "pre-grasp: 0.10 m out along part z");
    expect_near(g.motion_axis, {0, 0, -1}, "pull towards the camera");
    expect_near(g.motion_pivot, g.grasp, "pivot of a linear motion");
    EXPECT_NEAR(g.motion_amount, 0.10, kEps);
    // Approach +camera z, fingers closing along part y (camera -y): gripper x = y cross z = -x.
    expect_rotation(g.gripper, columns({-1, 0, 0}, {0, -1, 0}, {0, 0, 1}));
  }
}

TEST(GraspTarget, ButtonIsPushedAlongMinusZFromItsFace) {
  const GraspTarget g =
      grasp_target({PartClass::kSliderButton, Eigen::Matrix3d::Identity(), {0.1, 0.2, 0.8}, V{0.02, 0.02, 0.01}},
                   GraspConfig{});
  EXPECT_EQ(g.motion, Motion::kPushLinear);
  expect_near(g.grasp, {0.1, 0.2, 0.805}, "contact: centre of the +z face");
  expect_near(g.pre_grasp, {0.1, 0.2, 0.905}, "pre-grasp");
  expect_near(g.motion_axis, {0, 0, -1}, "push along -z");
  EXPECT_NEAR(g.motion_amount, 0.005, kEps);
  expect_rotation(g.gripper, columns({-1, 0, 0}, {0, 1, 0}, {0, 0, -1}));
}

TEST(GraspTarget, KnobTurnsAboutItsZ) {
  const GraspTarget g = grasp_target({PartClass::kHingeKnob, kFacing, {0, 0, 0.7}, std::nullopt}, GraspConfig{});
  EXPECT_EQ(g.motion, Motion::kTurnKnob);
  EXPECT_TRUE(g.is_rotation());
  expect_near(g.grasp, {0, 0, 0.7}, "grasp");
  expect_near(g.pre_grasp, {0, 0, 0.6}, "pre-grasp");
  expect_near(g.motion_axis, {0, 0, -1}, "axis: part z");
  expect_near(g.motion_pivot, {0, 0, 0.7}, "pivot: the knob's centre");
  EXPECT_NEAR(g.motion_amount, std::numbers::pi / 2, kEps);
}

TEST(GraspTarget, DoorOpensAboutItsHingeFromTheFreeEdge) {
  // Hinge vertical (part x = camera up = -y), front towards the camera (part z = -camera z),
  // so part y = z cross x = -camera x: the free edge is on the camera's left.
  const Eigen::Matrix3d R = columns({0, -1, 0}, {-1, 0, 0}, {0, 0, -1});
  ASSERT_NEAR(R.determinant(), 1, kEps);
  const GraspTarget g = grasp_target({PartClass::kHingeDoor, R, {0, 0, 1}, V{0.6, 0.4, 0.02}}, GraspConfig{});
  EXPECT_EQ(g.motion, Motion::kRotateHinge);
  expect_near(g.grasp, {-0.18, 0, 1}, "0.02 m in from the free edge (0.20 m from the centre)");
  expect_near(g.pre_grasp, {-0.28, 0, 1}, "0.10 m outside, in the door's plane");
  expect_near(g.motion_pivot, {0.2, 0, 1}, "on the hinge line");
  expect_near(g.motion_axis, {0, -1, 0}, "the hinge axis, part x");
  EXPECT_NEAR(g.motion_amount, std::numbers::pi / 3, kEps);
  // Approach along -part y (camera +x), fingers across the thickness (part z): gripper x = part x.
  expect_rotation(g.gripper, columns({0, -1, 0}, {0, 0, -1}, {1, 0, 0}));
  // The positive rotation swings the free edge towards the camera (the front).
  const Eigen::AngleAxisd open(g.motion_amount, g.motion_axis);
  const V swung = g.motion_pivot + open * (g.grasp - g.motion_pivot);
  EXPECT_LT(swung.z(), 1 - 0.3);
}

TEST(GraspTarget, HingeLidWithNominalSize) {
  const GraspTarget g =
      grasp_target({PartClass::kHingeLid, Eigen::Matrix3d::Identity(), {0, 0, 1}, std::nullopt}, GraspConfig{});
  EXPECT_EQ(g.motion, Motion::kRotateHinge);
  expect_near(g.grasp, {0, 0.13, 1}, "0.15 - 0.02 along y (nominal 0.30 m lid)");
  expect_near(g.pre_grasp, {0, 0.23, 1}, "pre-grasp");
  expect_near(g.motion_pivot, {0, -0.15, 1}, "hinge line");
  expect_near(g.motion_axis, {1, 0, 0}, "hinge axis");
  expect_rotation(g.gripper, columns({1, 0, 0}, {0, 0, 1}, {0, -1, 0}));
}

TEST(GraspTarget, SliderLidIsLiftedAlongZFromItsRim) {
  const GraspTarget g =
      grasp_target({PartClass::kSliderLid, Eigen::Matrix3d::Identity(), {0.1, 0, 0.9}, std::nullopt}, GraspConfig{});
  EXPECT_EQ(g.motion, Motion::kPullLinear);
  expect_near(g.grasp, {0.1, 0.105, 0.9}, "rim: 0.125 - 0.02 along y");
  expect_near(g.pre_grasp, {0.1, 0.205, 0.9}, "pre-grasp");
  expect_near(g.motion_axis, {0, 0, 1}, "slide axis");
  EXPECT_NEAR(g.motion_amount, 0.10, kEps);
}

TEST(GraspTarget, DrawerIsPulledAlongItsX) {
  // Pull-out axis towards the camera, part y = world up cross x, part z = up (camera -y).
  const Eigen::Matrix3d R = columns({0, 0, -1}, {1, 0, 0}, {0, -1, 0});
  ASSERT_NEAR(R.determinant(), 1, kEps);
  GraspConfig c;
  const GraspTarget g = grasp_target({PartClass::kSliderDrawer, R, {0, 0.1, 1.2}, V{0.4, 0.4, 0.15}}, c);
  EXPECT_EQ(g.motion, Motion::kPullLinear);
  expect_near(g.grasp, {0, 0.1, 1.0}, "the front face's centre");
  expect_near(g.pre_grasp, {0, 0.1, 0.9}, "pre-grasp");
  expect_near(g.motion_axis, {0, 0, -1}, "pull-out axis");
  EXPECT_NEAR(g.motion_amount, 0.20, kEps);
  expect_rotation(g.gripper, columns({0, -1, 0}, {1, 0, 0}, {0, 0, 1}));
}

TEST(GraspTarget, HandEyeCarriesEverythingIntoTheBaseFrame) {
  const GraspTarget cam =
      grasp_target({PartClass::kSliderButton, Eigen::Matrix3d::Identity(), {0.1, 0.2, 0.8}, V{0.02, 0.02, 0.01}},
                   GraspConfig{});
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.rotate(Eigen::AngleAxisd(std::numbers::pi / 2, V::UnitZ()));
  T.pretranslate(V{1, 2, 3});
  const GraspTarget base = transform(cam, T);
  expect_near(base.grasp, {0.8, 2.1, 3.805}, "points: rotated then translated");
  expect_near(base.pre_grasp, {0.8, 2.1, 3.905}, "pre-grasp");
  expect_near(base.motion_pivot, base.grasp, "pivot");
  expect_near(base.motion_axis, {0, 0, -1}, "directions: rotated only");
  expect_rotation(base.gripper, columns({0, -1, 0}, {-1, 0, 0}, {0, 0, -1}));
  EXPECT_EQ(base.motion, cam.motion);
  EXPECT_EQ(base.motion_amount, cam.motion_amount);
}

TEST(GraspTarget, CanonicalQuaternionsHaveOneForm) {
  const Eigen::Quaterniond a = canonical(Eigen::Quaterniond(-0.5, 0.5, -0.5, 0.5));
  EXPECT_EQ(a.coeffs(), Eigen::Vector4d(-0.5, 0.5, -0.5, 0.5));  // x y z w: w made positive
  const Eigen::Quaterniond b = canonical(Eigen::Quaterniond(-0.0, 0, -1, 0));  // 180 deg about y
  EXPECT_EQ(b.y(), 1);
  EXPECT_FALSE(std::signbit(b.w()));
  EXPECT_FALSE(std::signbit(b.x()));
}

TEST(GraspTarget, EveryClassGivesAConsistentTargetForAnyPose) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n;
  const GraspConfig c;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Matrix3d R = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
    const V t{n(rng), n(rng), 1 + std::abs(n(rng))};
    for (int k = 0; k < kNumPartClasses; ++k) {
      const GraspTarget g = grasp_target({static_cast<PartClass>(k), R, t, std::nullopt}, c);
      const Eigen::Matrix3d G = g.gripper.toRotationMatrix();
      EXPECT_NEAR((G.transpose() * G - Eigen::Matrix3d::Identity()).norm(), 0, 1e-9);
      EXPECT_NEAR(G.determinant(), 1, 1e-9);
      // The approach runs from pre-grasp to grasp along gripper z.
      expect_near((g.grasp - g.pre_grasp) / c.pre_grasp_distance, G.col(2), "approach = gripper z");
      EXPECT_NEAR(g.motion_axis.norm(), 1, 1e-9);
      EXPECT_NE(g.motion, Motion::kNone);
      if (g.is_rotation()) {  // the pivot lies on a line through the part, the axis along a part axis
        EXPECT_LT((g.motion_pivot - t).norm(), 0.5);
      } else {
        expect_near(g.motion_pivot, g.grasp, "linear pivot");
      }
    }
  }
}

}  // namespace
}  // namespace dfgap
