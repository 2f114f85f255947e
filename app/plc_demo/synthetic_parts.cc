#include "app/plc_demo/synthetic_parts.h"

#include <algorithm>

namespace dfgap::demo {
namespace {

Eigen::Matrix3d columns(const Eigen::Vector3d& x, const Eigen::Vector3d& y, const Eigen::Vector3d& z) {
  Eigen::Matrix3d m;
  m << x, y, z;
  return m;
}

// Part frames (gapartnet-facts: canonical part frames) as they face a camera looking at a cabinet
// front; camera frame x right, y down, z forward, so "up" is -y.
Eigen::Matrix3d facing_rotation(PartClass c) {
  const Eigen::Vector3d right{1, 0, 0}, up{0, -1, 0}, towards{0, 0, -1};
  switch (c) {
    case PartClass::kHingeDoor:  // hinge vertical, front towards the camera
      return columns(up, towards.cross(up), towards);
    case PartClass::kSliderDrawer:  // pulls out towards the camera, z up
      return columns(towards, up.cross(towards), up);
    case PartClass::kSliderLid:
    case PartClass::kHingeLid:  // lying flat, z up, hinge along x, free edge away from the camera
      return columns(right, up.cross(right), up);
    default:  // handles, buttons, knobs: z outward, towards the camera
      return columns(right, towards.cross(right), towards);
  }
}

std::array<double, 3> arr(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
std::array<double, 4> arr(const Eigen::Quaterniond& q) { return {q.w(), q.x(), q.y(), q.z()}; }

}  // namespace

plc::FrameValues frame_values(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& position,
                              const GraspTarget& g) {
  plc::FrameValues f;
  f.position = arr(position);
  f.rotation = arr(canonical(Eigen::Quaterniond(rotation)));
  f.pre_grasp = arr(g.pre_grasp);
  f.grasp = arr(g.grasp);
  f.gripper = arr(g.gripper);
  f.motion_axis = arr(g.motion_axis);
  f.motion_pivot = arr(g.motion_pivot);
  return f;
}

void fill_synthetic_parts(int n, const GraspConfig& grasp, const std::optional<Eigen::Isometry3d>& base_from_camera,
                          plc::ResultSnapshot& snapshot) {
  n = std::clamp(n, 0, plc::kMaxPartsCap);
  for (int i = 0; i < n; ++i) {
    const auto cls = static_cast<PartClass>(i % kNumPartClasses);
    const PartPose pose{cls, facing_rotation(cls), {-0.2 + 0.1 * (i % 5), -0.1 + 0.1 * (i / 5), 0.8}, std::nullopt};
    const GraspTarget g = grasp_target(pose, grasp);
    plc::PartRecord& p = snapshot.parts[size_t(i)];
    p = plc::PartRecord{};
    p.part_class = static_cast<uint16_t>(cls);
    p.score = 0.95 - 0.01 * i;
    p.uncertainty = 0.02 + 0.001 * i;
    p.motion = static_cast<uint16_t>(g.motion);
    p.has_grasp = true;
    p.motion_amount = g.motion_amount;
    p.motion_is_rotation = g.is_rotation();
    p.camera = frame_values(pose.rotation, pose.position, g);
    if (base_from_camera) {
      const Eigen::Isometry3d& T = *base_from_camera;
      p.has_base = true;
      p.base = frame_values(T.rotation() * pose.rotation, T * pose.position, transform(g, T));
    }
  }
  snapshot.count = static_cast<uint16_t>(n);
  snapshot.parts_detected = static_cast<uint16_t>(n);
}

}  // namespace dfgap::demo
