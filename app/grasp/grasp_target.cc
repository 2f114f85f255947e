#include "app/grasp/grasp_target.h"

#include <cmath>

namespace dfgap {
namespace {

Eigen::Quaterniond from_axes(const Eigen::Vector3d& y, const Eigen::Vector3d& z) {
  Eigen::Matrix3d m;
  m.col(0) = y.cross(z);
  m.col(1) = y;
  m.col(2) = z;
  return canonical(Eigen::Quaterniond(m));
}

}  // namespace

Eigen::Quaterniond canonical(const Eigen::Quaterniond& q) {
  Eigen::Quaterniond n = q.normalized();
  // q and -q are one rotation: the first component (w, x, y, z) that is not zero is made
  // positive, and the zeros are +0, so a PLC sees one form.
  for (double c : {n.w(), n.x(), n.y(), n.z()}) {
    if (std::abs(c) < 1e-12) continue;
    if (c < 0) n.coeffs() = -n.coeffs();
    break;
  }
  for (int k = 0; k < 4; ++k)
    if (std::abs(n.coeffs()[k]) < 1e-12) n.coeffs()[k] = 0.0;
  return n;
}

GraspTarget grasp_target(const GraspPart& part, const GraspConfig& c) {
  const Eigen::Vector3d X = part.rotation.col(0), Y = part.rotation.col(1), Z = part.rotation.col(2);
  const Eigen::Vector3d& t = part.position;
  const Eigen::Vector3d s = part.size.value_or(c.nominal_size[static_cast<size_t>(part.part_class)]);
  GraspTarget g;
  Eigen::Vector3d approach = -Z, closing = Y;  // gripper z and y
  switch (part.part_class) {
    case PartClass::kLineFixedHandle:
    case PartClass::kRoundFixedHandle:
    case PartClass::kHingeHandle:
      // Fingers wrap the bar across its short side, approaching against the outward normal;
      // the pull goes outward (for a hinge handle: its lift direction).
      g.grasp = t;
      approach = -Z;
      closing = Y;
      g.motion = Motion::kPullLinear;
      g.motion_axis = Z;
      g.motion_amount = c.handle_pull;
      break;
    case PartClass::kSliderButton:
      // Closed fingers touch the outer face's centre and push along -z.
      g.grasp = t + 0.5 * s.z() * Z;
      approach = -Z;
      closing = Y;
      g.motion = Motion::kPushLinear;
      g.motion_axis = -Z;
      g.motion_amount = c.press_depth;
      break;
    case PartClass::kHingeKnob:
      g.grasp = t;
      approach = -Z;
      closing = Y;
      g.motion = Motion::kTurnKnob;
      g.motion_axis = Z;
      g.motion_pivot = t;
      g.motion_amount = c.knob_turn;
      break;
    case PartClass::kHingeDoor:
    case PartClass::kHingeLid:
      // Pinch the free edge (+y, away from the hinge) across the panel's thickness, coming in
      // from outside the edge; open about the hinge line (x through the -y edge), which swings
      // the free edge towards +z, the front.
      g.grasp = t + (0.5 * s.y() - c.edge_inset) * Y;
      approach = -Y;
      closing = Z;
      g.motion = Motion::kRotateHinge;
      g.motion_axis = X;
      g.motion_pivot = t - 0.5 * s.y() * Y;
      g.motion_amount = c.open_angle;
      break;
    case PartClass::kSliderLid:
      // Pinch the rim at +y, lift along the slide axis z.
      g.grasp = t + (0.5 * s.y() - c.edge_inset) * Y;
      approach = -Y;
      closing = Z;
      g.motion = Motion::kPullLinear;
      g.motion_axis = Z;
      g.motion_amount = c.handle_pull;
      break;
    case PartClass::kSliderDrawer:
      // The front face's centre, approached against the pull-out axis; where a handle part is
      // detected on the drawer, its own target (pull along its +z, the same way) is the better one.
      g.grasp = t + 0.5 * s.x() * X;
      approach = -X;
      closing = Y;
      g.motion = Motion::kPullLinear;
      g.motion_axis = X;
      g.motion_amount = c.drawer_pull;
      break;
  }
  if (!g.is_rotation()) g.motion_pivot = g.grasp;
  g.pre_grasp = g.grasp - c.pre_grasp_distance * approach;
  g.gripper = from_axes(closing, approach);
  return g;
}

GraspTarget transform(const GraspTarget& g, const Eigen::Isometry3d& T) {
  GraspTarget out = g;
  const Eigen::Matrix3d R = T.rotation();
  out.pre_grasp = T * g.pre_grasp;
  out.grasp = T * g.grasp;
  out.motion_pivot = T * g.motion_pivot;
  out.motion_axis = R * g.motion_axis;
  out.gripper = canonical(Eigen::Quaterniond(R) * g.gripper);
  return out;
}

}  // namespace dfgap
