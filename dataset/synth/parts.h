#pragma once
// GAPart building blocks shared by the object categories: each adds a link (or a shell of the
// base) to an ArticulatedObject with its geometry, joint and canonical frame. Directions are unit
// vectors in object coordinates (z up, the object's front facing -x).
#include <Eigen/Dense>

#include "dataset/synth/articulation.h"

namespace dfgap::synth {

// Material ids of one object's surfaces.
struct Palette {
  int body, panel, interior, handle, button, knob, glass, accent;
};
Palette make_palette(ArticulatedObject& obj, Rng& rng, bool wooden = false);

// A box open on the face whose outward normal is `open`, with walls `t` thick.
void add_shell(ArticulatedObject& obj, int link, const Eigen::Vector3d& center, const Eigen::Vector3d& size,
               const Eigen::Vector3d& open, double t, int material);

// A door or lid: a panel turning about a hinge line; +angle swings it towards front_normal.
int add_hinged_panel(ArticulatedObject& obj, int parent, PartClass cls, const Eigen::Vector3d& center,
                     const Eigen::Vector3d& size, const Eigen::Vector3d& hinge_point,
                     const Eigen::Vector3d& hinge_axis, const Eigen::Vector3d& front_normal, double max_angle,
                     int material);
// A drawer whose front (centre, size) faces `outward`, sliding out up to `travel`.
int add_drawer(ArticulatedObject& obj, int parent, const Eigen::Vector3d& front_center,
               const Eigen::Vector3d& front_size, double depth, const Eigen::Vector3d& outward, double travel,
               int front_material, int tray_material);
int add_line_handle(ArticulatedObject& obj, int parent, const Eigen::Vector3d& surface_point,
                    const Eigen::Vector3d& outward, const Eigen::Vector3d& long_axis, double length,
                    double thickness, int material, bool bar_style);
int add_round_handle(ArticulatedObject& obj, int parent, const Eigen::Vector3d& surface_point,
                     const Eigen::Vector3d& outward, double radius, int material);
int add_button(ArticulatedObject& obj, int parent, const Eigen::Vector3d& surface_point,
               const Eigen::Vector3d& outward, double size, int material, bool round);
int add_knob(ArticulatedObject& obj, int parent, const Eigen::Vector3d& surface_point,
             const Eigen::Vector3d& outward, double radius, int material);
// A lid that slides along `slide` by up to `travel` (pot lids lift, box lids slide out).
int add_slider_lid(ArticulatedObject& obj, int parent, const Eigen::Vector3d& center, const Eigen::Vector3d& size,
                   const Eigen::Vector3d& slide, double travel, int material, bool round);
// A carrying handle that turns about the line through its two pivots (buckets, suitcases).
int add_hinge_handle(ArticulatedObject& obj, int parent, const Eigen::Vector3d& pivot_a,
                     const Eigen::Vector3d& pivot_b, const Eigen::Vector3d& lift, double reach, double thickness,
                     double min_angle, double max_angle, int material, bool arc);

}  // namespace dfgap::synth
