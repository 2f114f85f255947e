#pragma once
// A part's pose and grasp target as the register map publishes them (plc::PartRecord): what the
// application does for every part the model finds, and the PLC demo for its synthetic ones.
#include <optional>

#include <Eigen/Geometry>

#include "app/grasp/grasp_target.h"
#include "hal/plc/register_map.h"

namespace dfgap {

// One frame group's numbers: the pose (rotation in canonical quaternion form) and the target.
plc::FrameValues frame_values(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& position,
                              const GraspTarget& target);

// The whole record: class, score, uncertainty, grasp and motion in the camera frame and, with a
// hand-eye transform (base <- camera), in the robot base frame too.
plc::PartRecord part_record(const GraspPart& pose, double score, double uncertainty, const GraspConfig& grasp,
                            const std::optional<Eigen::Isometry3d>& base_from_camera);

}  // namespace dfgap
