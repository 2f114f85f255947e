#pragma once
// Triangle meshes of the primitives articulated objects are built from. Vertices carry a normal
// and a texture coordinate: the rest-pose object position, so solid textures stay on a part
// while it moves.
#include <cstdint>
#include <vector>

#include <Eigen/Dense>

namespace dfgap::synth {

struct Mesh {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;
  std::vector<Eigen::Vector3i> triangles;
  std::vector<int> triangle_material;

  void append(const Mesh& other);
};

// An axis-aligned box of `size` centred at `center`, then rotated by `rotation` about its centre.
Mesh make_box(const Eigen::Vector3d& center, const Eigen::Vector3d& size, int material,
              const Eigen::Matrix3d& rotation = Eigen::Matrix3d::Identity());
// A closed cylinder between the centres of its two caps.
Mesh make_cylinder(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius, int material,
                   int segments = 20);
// An open tube (no caps, both sides visible) between a and b, for pots, buckets and bins.
Mesh make_tube(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius, double thickness,
               int material, int segments = 28);

}  // namespace dfgap::synth
