#include "app/plc_demo/synthetic_parts.h"

#include <algorithm>

#include "app/grasp/part_record.h"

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

}  // namespace

void fill_synthetic_parts(int n, const GraspConfig& grasp, const std::optional<Eigen::Isometry3d>& base_from_camera,
                          plc::ResultSnapshot& snapshot) {
  n = std::clamp(n, 0, plc::kMaxPartsCap);
  for (int i = 0; i < n; ++i) {
    const auto cls = static_cast<PartClass>(i % kNumPartClasses);
    const GraspPart pose{cls, facing_rotation(cls), {-0.2 + 0.1 * (i % 5), -0.1 + 0.1 * (i / 5), 0.8}, std::nullopt};
    snapshot.parts[size_t(i)] = part_record(pose, 0.95 - 0.01 * i, 0.02 + 0.001 * i, grasp, base_from_camera);
  }
  snapshot.count = static_cast<uint16_t>(n);
  snapshot.parts_detected = static_cast<uint16_t>(n);
}

}  // namespace dfgap::demo
