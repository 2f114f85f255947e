#pragma once
// Grasp targets from a part's class and pose (paper section 5.5; GAPartNet's part frames, see
// docs/modbus.md "Grasp targets"): where the gripper goes before and at the grasp, how it is
// oriented, and the motion that works the part — pull a handle or drawer along its axis, push a
// button along -z, open a door or lid about its hinge from the free edge, turn a knob about z.
// Geometry only: no devices, no model. Everything is in the frame the pose is given in (the
// camera's); transform() carries a target into the robot base frame with the hand-eye transform.
//
// Gripper frame: +z is the approach direction (pre-grasp -> grasp), the fingers close along +-y,
// x = y cross z. The model gives pose, not size: extents come from the caller where known, else
// from per-class nominal sizes in the configuration.
#include <array>
#include <cstdint>
#include <optional>

#include <Eigen/Geometry>

#include "dataset/gapart.h"

namespace dfgap {

enum class Motion : uint16_t {  // the register map's motion code (docs/modbus.md)
  kNone = 0,
  kPullLinear = 1,    // along motion_axis by motion_amount metres
  kPushLinear = 2,    // along motion_axis (into the part) by motion_amount metres
  kRotateHinge = 3,   // about motion_axis through motion_pivot, motion_amount radians, right-handed
  kTurnKnob = 4,      // as kRotateHinge, the axis through the knob's centre
};

struct GraspConfig {
  double pre_grasp_distance = 0.10;  // m back from the grasp along the approach
  double edge_inset = 0.02;          // m from a free edge to where the fingers close (doors, lids)
  double handle_pull = 0.10;         // m: fixed and hinge handles, slider lids
  double drawer_pull = 0.20;         // m
  double press_depth = 0.005;        // m: buttons
  double open_angle = 1.0471975511965976;   // rad (60 deg): doors, hinge lids
  double knob_turn = 1.5707963267948966;    // rad (90 deg)
  // Part bbox extents (x, y, z of the part frame, m) when the caller has none; by PartClass.
  std::array<Eigen::Vector3d, kNumPartClasses> nominal_size = {{
      {0.12, 0.02, 0.03},   // line_fixed_handle: long along x
      {0.03, 0.03, 0.03},   // round_fixed_handle
      {0.02, 0.02, 0.01},   // slider_button
      {0.60, 0.40, 0.02},   // hinge_door: hinge length x, hinge-to-free-edge y, thickness z
      {0.40, 0.40, 0.15},   // slider_drawer: depth x (pull-out), width y, height z
      {0.25, 0.25, 0.02},   // slider_lid
      {0.30, 0.30, 0.02},   // hinge_lid
      {0.04, 0.04, 0.03},   // hinge_knob
      {0.15, 0.02, 0.03},   // hinge_handle
  }};
};

// A part as grasp planning needs it: class, pose and size. Not named PartPose: dataset/view.h has
// a PartPose (R, t) in this namespace too, and dfgap-edge links both.
struct GraspPart {
  PartClass part_class = PartClass::kLineFixedHandle;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // part frame -> camera (columns: part x, y, z)
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      // part bbox centre, m
  std::optional<Eigen::Vector3d> size;                     // bbox extents, m; nominal when absent
};

struct GraspTarget {
  Motion motion = Motion::kNone;
  Eigen::Vector3d pre_grasp = Eigen::Vector3d::Zero();
  Eigen::Vector3d grasp = Eigen::Vector3d::Zero();          // TCP at the grasp; the contact for a push
  Eigen::Quaterniond gripper = Eigen::Quaterniond::Identity();
  Eigen::Vector3d motion_axis = Eigen::Vector3d::Zero();    // unit
  Eigen::Vector3d motion_pivot = Eigen::Vector3d::Zero();   // on the axis (rotations); the grasp otherwise
  double motion_amount = 0;                                 // m or rad
  bool is_rotation() const { return motion == Motion::kRotateHinge || motion == Motion::kTurnKnob; }
};

GraspTarget grasp_target(const GraspPart& part, const GraspConfig& config);
// The same target in another frame: T maps points of the target's frame into it (for the robot
// base frame: T = base <- camera, the hand-eye calibration).
GraspTarget transform(const GraspTarget& target, const Eigen::Isometry3d& T);
// Unit, w >= 0 (where w is 0, the first non-zero of x, y, z is positive), no negative zeros:
// the one form the register map publishes for a rotation.
Eigen::Quaterniond canonical(const Eigen::Quaterniond& q);

}  // namespace dfgap
