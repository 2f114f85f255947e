#include "dataset/synth/camera.h"

#include <cmath>

#include "common/angles.h"

namespace dfgap::synth {
namespace {

using V = Eigen::Vector3d;

// Pinhole intrinsics from the horizontal field of view, square pixels, centred.
Eigen::Matrix3d intrinsics(const SynthConfig& c) {
  const double f = (c.width / 2.0) / std::tan(radians(c.fov_deg) / 2);
  Eigen::Matrix3d K;
  K << f, 0, (c.width - 1) / 2.0, 0, f, (c.height - 1) / 2.0, 0, 0, 1;
  return K;
}

// OpenCV axes for a camera at `position` looking at `target`, with no roll (x right, y down).
void look_at(CameraModel& cam, const V& position, const V& target) {
  cam.position = position;
  const V forward = (target - position).normalized();
  const V right = forward.cross(V::UnitZ()).normalized();
  const V down = forward.cross(right);
  cam.cam_to_world << right, down, forward;
}

// GAPartNet's renderer: a point on a sphere section around the origin, looking near the origin.
void on_sphere(const SynthConfig& c, CameraModel& cam, Rng& rng) {
  const double polar = radians(rng.uniform(c.polar_min_deg, c.polar_max_deg));
  const double az = radians(rng.uniform(c.azimuth_min_deg, c.azimuth_max_deg));
  const double r = rng.uniform(c.radius_min, c.radius_max);
  const V position = r * V(std::sin(polar) * std::cos(az), std::sin(polar) * std::sin(az), std::cos(polar));
  const V target(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1));
  look_at(cam, position, target);
}

// A gripper approaching the object's front: aimed at a point of the front face, from a direction
// within the cone around the face's normal (-x), at arm's-length distances.
void in_front(const SynthConfig& c, const Eigen::AlignedBox3d& box, CameraModel& cam, Rng& rng) {
  const V lo = box.min(), hi = box.max(), mid = box.center();
  const V aim(lo.x(), mid.y() + rng.uniform(-1, 1) * c.aim_fraction * (hi.y() - lo.y()) / 2,
              mid.z() + rng.uniform(-1, 1) * c.aim_fraction * (hi.z() - lo.z()) / 2);
  const double cos_cone = std::cos(radians(c.front_cone_deg));
  double yaw = 0, elevation = 0;
  for (int tries = 0; tries < 64; ++tries) {  // rejection: the corners of yaw x elevation leave the cone
    yaw = radians(rng.uniform(-c.front_cone_deg, c.front_cone_deg));
    elevation = radians(rng.uniform(c.elevation_min_deg, c.elevation_max_deg));
    if (std::cos(yaw) * std::cos(elevation) >= cos_cone) break;
    yaw = elevation = 0;
  }
  const V out(-std::cos(elevation) * std::cos(yaw), std::cos(elevation) * std::sin(yaw), std::sin(elevation));
  const double d = rng.uniform(c.front_distance_min, c.front_distance_max);
  look_at(cam, aim + d * out, aim);
}

}  // namespace

CameraModel sample_camera(const SynthConfig& c, const Eigen::AlignedBox3d& box, Rng& rng) {
  CameraModel cam;
  cam.width = c.width;
  cam.height = c.height;
  cam.K = intrinsics(c);
  if (c.preset == CameraPreset::kGripper)
    in_front(c, box, cam, rng);
  else
    on_sphere(c, cam, rng);
  return cam;
}

}  // namespace dfgap::synth
