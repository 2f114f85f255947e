#pragma once
// Angles are written in degrees where people write them (configs, category designs, tests) and
// used in radians in the geometry.
#include <numbers>

#include <Eigen/Geometry>

namespace dfgap {

constexpr double radians(double degrees) { return degrees * std::numbers::pi / 180.0; }

// The rotation by `degrees` about `axis` (of any length).
inline Eigen::Matrix3d rotation_about(const Eigen::Vector3d& axis, double degrees) {
  return Eigen::AngleAxisd(radians(degrees), axis.normalized()).toRotationMatrix();
}

}  // namespace dfgap
