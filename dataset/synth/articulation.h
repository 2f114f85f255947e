#pragma once
// Articulated objects as a tree of links joined by fixed, revolute or prismatic joints, in the
// manner of a URDF: every link's geometry is given in object coordinates at rest (all joints at
// 0), and a joint moves its link (and the link's children) about / along an axis through a point.
// A link may be a GAPart; its canonical frame is fixed at rest by the rules of GAPartNet's
// annotation (gapartnet-facts.md) and moves with the link.
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "dataset/gapart.h"
#include "dataset/synth/mesh.h"
#include "dataset/synth/rng.h"
#include "dataset/synth/shading.h"

namespace dfgap::synth {

enum class JointType { kFixed, kRevolute, kPrismatic };

struct Joint {
  JointType type = JointType::kFixed;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // a point on the axis, object coordinates
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double lower = 0, upper = 0;
  double closed_probability = 0.3;  // how often a view shows the joint at its lower limit
};

struct Link {
  std::string name;
  int parent = -1;
  Joint joint;
  Mesh mesh;
  std::optional<PartClass> gapart;
  Eigen::Matrix3d canonical = Eigen::Matrix3d::Identity();  // part axes (columns) at rest
};

struct ArticulatedObject {
  std::string category;
  std::vector<Link> links;  // links[0] is the base; parents come before children
  std::vector<Material> materials;

  ArticulatedObject();
  int add_link(const std::string& name, int parent, const Joint& joint = {});
  int add_material(const Material& m);
  void add(int link, const Mesh& mesh) { links[link].mesh.append(mesh); }
  // Moves and scales every link so the rest-pose bounding box is centred at the origin and its
  // diagonal is `diagonal` metres; returns the scale factor applied.
  double normalize(double diagonal);
  // The rest-pose bounding box and its diagonal (metres as built: categories build at life size).
  Eigen::AlignedBox3d rest_box() const;
  double rest_diagonal() const;
};

// The tight box of a GAPart link's rest geometry in its canonical frame (centre in object
// coordinates): the annotations and the frame-convention test measure the same box.
struct PartBox {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
};
PartBox fit_part_box(const Link& link);

// Rest-to-posed transform of every link for one joint value per link (0 for fixed joints).
std::vector<Eigen::Isometry3d> link_poses(const ArticulatedObject& obj, const std::vector<double>& qpos);
std::vector<double> sample_joint_state(const ArticulatedObject& obj, Rng& rng);

// Canonical frames of GAPartNet's annotation, from the geometry at rest.
Eigen::Matrix3d hinge_frame(const Eigen::Vector3d& hinge_axis, const Eigen::Vector3d& front_normal,
                            const Eigen::Vector3d& hinge_point, const Eigen::Vector3d& panel_center);
Eigen::Matrix3d drawer_frame(const Eigen::Vector3d& pull_axis);
Eigen::Matrix3d button_frame(const Eigen::Vector3d& outward);  // buttons, knobs, round handles
Eigen::Matrix3d line_handle_frame(const Eigen::Vector3d& outward, const Eigen::Vector3d& long_axis);
Eigen::Matrix3d slider_lid_frame(const Eigen::Vector3d& slide_axis);
Eigen::Matrix3d hinge_handle_frame(const Eigen::Vector3d& joint_axis, const Eigen::Vector3d& lift);

}  // namespace dfgap::synth
