#include "dataset/synth/articulation.h"

#include <cmath>

namespace dfgap::synth {
namespace {

Eigen::Matrix3d columns(const Eigen::Vector3d& x, const Eigen::Vector3d& y, const Eigen::Vector3d& z) {
  Eigen::Matrix3d m;
  m << x.normalized(), y.normalized(), z.normalized();
  return m;
}

// The rest-pose bounding box of every link's geometry, as float corners.
void rest_bounds(const ArticulatedObject& obj, Eigen::Vector3f& lo, Eigen::Vector3f& hi) {
  lo = Eigen::Vector3f::Constant(1e9f);
  hi = Eigen::Vector3f::Constant(-1e9f);
  for (const auto& l : obj.links)
    for (const auto& p : l.mesh.positions) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
}

}  // namespace

ArticulatedObject::ArticulatedObject() { links.push_back(Link{"base", -1, {}, {}, std::nullopt, {}}); }

int ArticulatedObject::add_link(const std::string& name, int parent, const Joint& joint) {
  Link l;
  l.name = name;
  l.parent = parent;
  l.joint = joint;
  l.joint.axis.normalize();
  links.push_back(std::move(l));
  return static_cast<int>(links.size()) - 1;
}

int ArticulatedObject::add_material(const Material& m) {
  materials.push_back(m);
  return static_cast<int>(materials.size()) - 1;
}

Eigen::AlignedBox3d ArticulatedObject::rest_box() const {
  Eigen::Vector3f lo, hi;
  rest_bounds(*this, lo, hi);
  return Eigen::AlignedBox3d(lo.cast<double>(), hi.cast<double>());
}

double ArticulatedObject::rest_diagonal() const {
  Eigen::Vector3f lo, hi;
  rest_bounds(*this, lo, hi);
  return static_cast<double>((hi - lo).norm());
}

double ArticulatedObject::normalize(double diagonal) {
  Eigen::Vector3f lo, hi;
  rest_bounds(*this, lo, hi);
  const Eigen::Vector3d center = ((lo + hi) / 2).cast<double>();
  const double s = diagonal / static_cast<double>((hi - lo).norm());
  for (auto& l : links) {
    for (auto& p : l.mesh.positions) p = ((p.cast<double>() - center) * s).cast<float>();
    l.joint.origin = (l.joint.origin - center) * s;
    if (l.joint.type == JointType::kPrismatic) {
      l.joint.lower *= s;
      l.joint.upper *= s;
    }
  }
  return s;
}

PartBox fit_part_box(const Link& link) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = Eigen::Vector3d::Constant(-1e9);
  for (const auto& p : link.mesh.positions) {
    const Eigen::Vector3d q = link.canonical.transpose() * p.cast<double>();
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  return {link.canonical * ((lo + hi) / 2), hi - lo};
}

std::vector<Eigen::Isometry3d> link_poses(const ArticulatedObject& obj, const std::vector<double>& q) {
  std::vector<Eigen::Isometry3d> T(obj.links.size(), Eigen::Isometry3d::Identity());
  for (size_t i = 1; i < obj.links.size(); ++i) {
    const Link& l = obj.links[i];
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    if (l.joint.type == JointType::kRevolute) {
      motion.translate(l.joint.origin);
      motion.rotate(Eigen::AngleAxisd(q[i], l.joint.axis));
      motion.translate(-l.joint.origin);
    } else if (l.joint.type == JointType::kPrismatic) {
      motion.translate(l.joint.axis * q[i]);
    }
    T[i] = T[l.parent] * motion;
  }
  return T;
}

std::vector<double> sample_joint_state(const ArticulatedObject& obj, Rng& rng) {
  std::vector<double> q(obj.links.size(), 0.0);
  for (size_t i = 1; i < obj.links.size(); ++i) {
    const Joint& j = obj.links[i].joint;
    if (j.type == JointType::kFixed) continue;
    q[i] = rng.chance(j.closed_probability) ? j.lower : rng.uniform(j.lower, j.upper);
  }
  return q;
}

Eigen::Matrix3d hinge_frame(const Eigen::Vector3d& axis, const Eigen::Vector3d& n, const Eigen::Vector3d& h,
                            const Eigen::Vector3d& c) {
  // +z the front normal, +y from the hinge towards the free edge, +x = y cross z along the hinge.
  const Eigen::Vector3d a = axis.normalized();
  Eigen::Vector3d y = (c - h) - a * a.dot(c - h);
  y = (y - n.normalized() * n.normalized().dot(y)).normalized();
  const Eigen::Vector3d z = n.normalized();
  return columns(y.cross(z), y, z);
}

Eigen::Matrix3d drawer_frame(const Eigen::Vector3d& pull) {
  const Eigen::Vector3d x = pull.normalized();
  const Eigen::Vector3d y = Eigen::Vector3d::UnitZ().cross(x).normalized();
  return columns(x, y, x.cross(y));
}

Eigen::Matrix3d button_frame(const Eigen::Vector3d& outward) {
  // GAPartNet: +z outward; +y towards world-down when z is not vertical, world +/-y when it is.
  const Eigen::Vector3d z = outward.normalized();
  Eigen::Vector3d x;
  if (std::abs(z.z() - 1.0) > 1e-5 && std::abs(z.z() + 1.0) > 1e-5)
    x = Eigen::Vector3d(0, 0, -1).cross(z);
  else if (z.z() > 0)
    x = Eigen::Vector3d(0, 1, 0).cross(z);
  else
    x = Eigen::Vector3d(0, -1, 0).cross(z);
  x.normalize();
  return columns(x, z.cross(x), z);
}

Eigen::Matrix3d line_handle_frame(const Eigen::Vector3d& outward, const Eigen::Vector3d& long_axis) {
  const Eigen::Vector3d z = outward.normalized();
  const Eigen::Vector3d x = (long_axis - z * z.dot(long_axis)).normalized();
  return columns(x, z.cross(x), z);
}

Eigen::Matrix3d slider_lid_frame(const Eigen::Vector3d& slide) {
  // GAPartNet: +z the slide axis, +y = z cross world -x, +x = y cross z.
  const Eigen::Vector3d z = slide.normalized();
  Eigen::Vector3d y = z.cross(Eigen::Vector3d(-1, 0, 0));
  if (y.norm() < 1e-6) y = z.cross(Eigen::Vector3d(0, 0, 1));
  y.normalize();
  return columns(y.cross(z), y, z);
}

Eigen::Matrix3d hinge_handle_frame(const Eigen::Vector3d& joint_axis, const Eigen::Vector3d& lift) {
  const Eigen::Vector3d x = joint_axis.normalized();
  const Eigen::Vector3d z = (lift - x * x.dot(lift)).normalized();
  return columns(x, z.cross(x), z);
}

}  // namespace dfgap::synth
