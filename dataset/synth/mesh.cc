#include "dataset/synth/mesh.h"

#include <cmath>
#include <numbers>

namespace dfgap::synth {
namespace {

Eigen::Matrix3d frame_along(const Eigen::Vector3d& axis) {
  const Eigen::Vector3d w = axis.normalized();
  const Eigen::Vector3d helper = std::abs(w.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d u = helper.cross(w).normalized();
  Eigen::Matrix3d m;
  m << u, w.cross(u), w;
  return m;
}

void add_quad(Mesh& m, const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
              const Eigen::Vector3f& d, const Eigen::Vector3f& n, int material) {
  const int base = static_cast<int>(m.positions.size());
  for (const auto& p : {a, b, c, d}) {
    m.positions.push_back(p);
    m.normals.push_back(n);
  }
  m.triangles.emplace_back(base, base + 1, base + 2);
  m.triangles.emplace_back(base, base + 2, base + 3);
  m.triangle_material.push_back(material);
  m.triangle_material.push_back(material);
}

// The side wall of a cylinder of radius r around frame's z from 0 to len, normals facing `sign`.
void add_wall(Mesh& m, const Eigen::Matrix3d& f, const Eigen::Vector3d& a, double len, double r,
              double sign, int segments, int material) {
  const int base = static_cast<int>(m.positions.size());
  for (int i = 0; i <= segments; ++i) {
    const double th = 2 * std::numbers::pi * i / segments;
    const Eigen::Vector3d radial = f.col(0) * std::cos(th) + f.col(1) * std::sin(th);
    for (int e = 0; e < 2; ++e) {
      m.positions.push_back((a + radial * r + f.col(2) * (e * len)).cast<float>());
      m.normals.push_back((radial * sign).cast<float>());
    }
  }
  for (int i = 0; i < segments; ++i) {
    const int v = base + 2 * i;
    m.triangles.emplace_back(v, v + 2, v + 1);
    m.triangles.emplace_back(v + 1, v + 2, v + 3);
    m.triangle_material.push_back(material);
    m.triangle_material.push_back(material);
  }
}

void add_disc(Mesh& m, const Eigen::Matrix3d& f, const Eigen::Vector3d& c, double r_in, double r_out,
              const Eigen::Vector3d& n, int segments, int material) {
  const int base = static_cast<int>(m.positions.size());
  for (int i = 0; i <= segments; ++i) {
    const double th = 2 * std::numbers::pi * i / segments;
    const Eigen::Vector3d radial = f.col(0) * std::cos(th) + f.col(1) * std::sin(th);
    m.positions.push_back((c + radial * r_in).cast<float>());
    m.positions.push_back((c + radial * r_out).cast<float>());
    m.normals.push_back(n.cast<float>());
    m.normals.push_back(n.cast<float>());
  }
  for (int i = 0; i < segments; ++i) {
    const int v = base + 2 * i;
    m.triangles.emplace_back(v, v + 1, v + 3);
    m.triangles.emplace_back(v, v + 3, v + 2);
    m.triangle_material.push_back(material);
    m.triangle_material.push_back(material);
  }
}

}  // namespace

void Mesh::append(const Mesh& o) {
  const int base = static_cast<int>(positions.size());
  positions.insert(positions.end(), o.positions.begin(), o.positions.end());
  normals.insert(normals.end(), o.normals.begin(), o.normals.end());
  for (const auto& t : o.triangles) triangles.push_back(t + Eigen::Vector3i::Constant(base));
  triangle_material.insert(triangle_material.end(), o.triangle_material.begin(), o.triangle_material.end());
}

Mesh make_box(const Eigen::Vector3d& center, const Eigen::Vector3d& size, int material,
              const Eigen::Matrix3d& rotation) {
  Mesh m;
  const Eigen::Vector3d h = size / 2;
  auto P = [&](double x, double y, double z) -> Eigen::Vector3f {
    return (center + rotation * Eigen::Vector3d(x * h.x(), y * h.y(), z * h.z())).cast<float>();
  };
  auto N = [&](double x, double y, double z) -> Eigen::Vector3f { return (rotation * Eigen::Vector3d(x, y, z)).cast<float>(); };
  add_quad(m, P(1, -1, -1), P(1, 1, -1), P(1, 1, 1), P(1, -1, 1), N(1, 0, 0), material);
  add_quad(m, P(-1, 1, -1), P(-1, -1, -1), P(-1, -1, 1), P(-1, 1, 1), N(-1, 0, 0), material);
  add_quad(m, P(1, 1, -1), P(-1, 1, -1), P(-1, 1, 1), P(1, 1, 1), N(0, 1, 0), material);
  add_quad(m, P(-1, -1, -1), P(1, -1, -1), P(1, -1, 1), P(-1, -1, 1), N(0, -1, 0), material);
  add_quad(m, P(-1, -1, 1), P(1, -1, 1), P(1, 1, 1), P(-1, 1, 1), N(0, 0, 1), material);
  add_quad(m, P(-1, 1, -1), P(1, 1, -1), P(1, -1, -1), P(-1, -1, -1), N(0, 0, -1), material);
  return m;
}

Mesh make_cylinder(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius, int material,
                   int segments) {
  Mesh m;
  const Eigen::Vector3d axis = b - a;
  const Eigen::Matrix3d f = frame_along(axis);
  add_wall(m, f, a, axis.norm(), radius, 1.0, segments, material);
  add_disc(m, f, a, 0.0, radius, -f.col(2), segments, material);
  add_disc(m, f, b, 0.0, radius, f.col(2), segments, material);
  return m;
}

Mesh make_tube(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius, double thickness,
               int material, int segments) {
  Mesh m;
  const Eigen::Vector3d axis = b - a;
  const Eigen::Matrix3d f = frame_along(axis);
  add_wall(m, f, a, axis.norm(), radius, 1.0, segments, material);
  add_wall(m, f, a, axis.norm(), radius - thickness, -1.0, segments, material);
  add_disc(m, f, b, radius - thickness, radius, f.col(2), segments, material);
  return m;
}

}  // namespace dfgap::synth
