#include "app/grasp/part_record.h"

namespace dfgap {
namespace {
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

plc::PartRecord part_record(const GraspPart& pose, double score, double uncertainty, const GraspConfig& grasp,
                            const std::optional<Eigen::Isometry3d>& base_from_camera) {
  const GraspTarget g = grasp_target(pose, grasp);
  plc::PartRecord p;
  p.part_class = static_cast<uint16_t>(pose.part_class);
  p.score = score;
  p.uncertainty = uncertainty;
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
  return p;
}

}  // namespace dfgap
