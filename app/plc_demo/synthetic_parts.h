#pragma once
// The demo's stand-in for the model: a fixed scene of parts facing the camera, with their grasp
// targets, so a PLC programmer (and the tests) can read known numbers from the register map.
// Part i has class i % 9, score 0.95 - 0.01 i, uncertainty 0.020 + 0.001 i and its centre at
// x = -0.2 + 0.1 (i % 5), y = -0.1 + 0.1 (i / 5), z = 0.8 m in the camera frame.
#include <optional>

#include <Eigen/Geometry>

#include "app/grasp/grasp_target.h"
#include "hal/plc/register_map.h"

namespace dfgap::demo {

// Fills parts [0, n) of snapshot (n <= 16) and sets count and parts_detected; with a hand-eye
// transform (base <- camera) the base-frame group too.
void fill_synthetic_parts(int n, const GraspConfig& grasp, const std::optional<Eigen::Isometry3d>& base_from_camera,
                          plc::ResultSnapshot& snapshot);

}  // namespace dfgap::demo
