#include "dataset/synth/parts.h"

#include <cmath>
#include <numbers>
#include <string>

namespace dfgap::synth {
namespace {

using V = Eigen::Vector3d;

std::string link_name(const ArticulatedObject& obj) { return "link_" + std::to_string(obj.links.size()); }

Joint fixed() { return Joint{}; }

Joint revolute(const V& origin, const V& axis, double lower, double upper, double closed_probability = 0.3) {
  return Joint{JointType::kRevolute, origin, axis, lower, upper, closed_probability};
}

Joint prismatic(const V& axis, double upper, double closed_probability = 0.3) {
  return Joint{JointType::kPrismatic, V::Zero(), axis, 0.0, upper, closed_probability};
}

// Any unit vector perpendicular to n, chosen deterministically.
V perpendicular(const V& n) {
  const V helper = std::abs(n.z()) < 0.9 ? V::UnitZ() : V::UnitX();
  return helper.cross(n).normalized();
}

}  // namespace

Palette make_palette(ArticulatedObject& obj, Rng& rng, bool wooden) {
  Palette p{};
  p.body = obj.add_material(wooden ? wood_material(rng) : painted_material(rng));
  p.panel = rng.chance(0.6) ? p.body : obj.add_material(rng.chance(0.3) ? wood_material(rng) : painted_material(rng));
  Material inner = obj.materials[p.body];
  inner.albedo *= 0.6f;
  inner.albedo2 *= 0.6f;
  p.interior = obj.add_material(inner);
  p.handle = obj.add_material(rng.chance(0.65) ? metal_material(rng) : plastic_material(rng));
  p.button = obj.add_material(plastic_material(rng));
  p.knob = obj.add_material(rng.chance(0.5) ? metal_material(rng) : plastic_material(rng, rng.chance(0.5)));
  p.glass = obj.add_material(glass_material(rng));
  p.accent = obj.add_material(rng.chance(0.5) ? rubber_material(rng) : plastic_material(rng, true));
  return p;
}

void add_shell(ArticulatedObject& obj, int link, const V& c, const V& size, const V& open, double t, int m) {
  for (int axis = 0; axis < 3; ++axis)
    for (int sign = -1; sign <= 1; sign += 2) {
      V n = V::Zero();
      n[axis] = sign;
      if (n.dot(open) > 0.5) continue;
      V wall_size = size;
      wall_size[axis] = t;
      V wall_c = c;
      wall_c[axis] += sign * (size[axis] - t) / 2;
      obj.add(link, make_box(wall_c, wall_size, m));
    }
}

int add_hinged_panel(ArticulatedObject& obj, int parent, PartClass cls, const V& c, const V& size,
                     const V& hinge_point, const V& hinge_axis, const V& n, double max_angle, int m) {
  const Eigen::Matrix3d frame = hinge_frame(hinge_axis, n, hinge_point, c);
  // The axis is the frame's +x, so +angle turns +y (the free edge) towards +z (the front).
  const int link = obj.add_link(link_name(obj), parent, revolute(hinge_point, frame.col(0), 0, max_angle));
  obj.add(link, make_box(c, size, m));
  obj.links[link].gapart = cls;
  obj.links[link].canonical = frame;
  return link;
}

int add_drawer(ArticulatedObject& obj, int parent, const V& fc, const V& fs, double depth, const V& out,
               double travel, int front_m, int tray_m) {
  const int link = obj.add_link(link_name(obj), parent, prismatic(out, travel));
  const V o = out.normalized();
  const double t = fs.cwiseProduct(o).cwiseAbs().sum();  // front thickness along `out`
  obj.add(link, make_box(fc, fs, front_m));
  // The tray behind the front: bottom, two sides and a back, slightly inset.
  const V side = V::UnitZ().cross(o).normalized();  // drawers pull out horizontally
  const double width = side.cwiseAbs().dot(fs) * 0.92, height = fs.z() * 0.8;
  const double wall = std::max(0.01, t * 0.4);
  const V tray_c = fc - o * (t / 2 + depth / 2) - V::UnitZ() * (fs.z() * 0.08);
  auto box_along = [&](const V& center, double along_o, double along_side, double along_z) {
    V s = o.cwiseAbs() * along_o + side.cwiseAbs() * along_side + V::UnitZ() * along_z;
    obj.add(link, make_box(center, s, tray_m));
  };
  box_along(tray_c - V::UnitZ() * (height / 2), depth, width, wall);
  box_along(tray_c + side * (width / 2), depth, wall, height);
  box_along(tray_c - side * (width / 2), depth, wall, height);
  box_along(tray_c - o * (depth / 2), wall, width, height);
  obj.links[link].gapart = PartClass::kSliderDrawer;
  obj.links[link].canonical = drawer_frame(o);
  return link;
}

int add_line_handle(ArticulatedObject& obj, int parent, const V& p, const V& out, const V& long_axis,
                    double length, double thick, int m, bool bar_style) {
  const int link = obj.add_link(link_name(obj), parent, fixed());
  const V o = out.normalized(), l = long_axis.normalized();
  const double standoff = thick * 2.5;
  const V a = p + o * standoff - l * (length / 2), b = p + o * standoff + l * (length / 2);
  if (bar_style) {
    obj.add(link, make_cylinder(a, b, thick / 2, m, 14));
    const double inset = length * 0.12;
    obj.add(link, make_cylinder(p - l * (length / 2 - inset), a + l * inset, thick * 0.35, m, 10));
    obj.add(link, make_cylinder(p + l * (length / 2 - inset), b - l * inset, thick * 0.35, m, 10));
  } else {
    // A flat pull: one box bar standing off the surface on a plinth.
    const V side = o.cross(l);
    Eigen::Matrix3d R;
    R << l, side, o;
    obj.add(link, make_box(p + o * (standoff * 0.75), V(length, thick * 1.4, thick * 1.5), m, R));
  }
  obj.links[link].gapart = PartClass::kLineFixedHandle;
  obj.links[link].canonical = line_handle_frame(o, l);
  return link;
}

int add_round_handle(ArticulatedObject& obj, int parent, const V& p, const V& out, double r, int m) {
  const int link = obj.add_link(link_name(obj), parent, fixed());
  const V o = out.normalized();
  obj.add(link, make_cylinder(p, p + o * r * 1.2, r * 0.45, m, 14));
  obj.add(link, make_cylinder(p + o * r * 1.1, p + o * r * 1.8, r, m, 20));
  obj.links[link].gapart = PartClass::kRoundFixedHandle;
  obj.links[link].canonical = button_frame(o);
  return link;
}

int add_button(ArticulatedObject& obj, int parent, const V& p, const V& out, double size, int m, bool round) {
  const V o = out.normalized();
  const double h = size * 0.35;
  const int link = obj.add_link(link_name(obj), parent, prismatic(-o, h * 0.6, 0.6));
  if (round) {
    obj.add(link, make_cylinder(p - o * h * 0.5, p + o * h, size / 2, m, 16));
  } else {
    Eigen::Matrix3d R;
    R << perpendicular(o), o.cross(perpendicular(o)), o;
    obj.add(link, make_box(p + o * (h * 0.25), V(size, size * 0.8, h * 1.5), m, R));
  }
  obj.links[link].gapart = PartClass::kSliderButton;
  obj.links[link].canonical = button_frame(o);
  return link;
}

int add_knob(ArticulatedObject& obj, int parent, const V& p, const V& out, double r, int m) {
  const V o = out.normalized();
  const int link = obj.add_link(link_name(obj), parent, revolute(p, o, 0, 2 * std::numbers::pi, 0.05));
  const double h = r * 0.9;
  obj.add(link, make_cylinder(p, p + o * h, r, m, 24));
  // A grip bar across the face shows which way the knob is turned.
  const V across = perpendicular(o);
  Eigen::Matrix3d R;
  R << across, o.cross(across), o;
  obj.add(link, make_box(p + o * (h + r * 0.25), V(r * 1.8, r * 0.35, r * 0.5), m, R));
  obj.links[link].gapart = PartClass::kHingeKnob;
  obj.links[link].canonical = button_frame(o);
  return link;
}

int add_slider_lid(ArticulatedObject& obj, int parent, const V& c, const V& size, const V& slide, double travel,
                   int m, bool round) {
  const int link = obj.add_link(link_name(obj), parent, prismatic(slide, travel));
  if (round) {
    const double r = std::max(size.x(), size.y()) / 2;
    obj.add(link, make_cylinder(c - V::UnitZ() * (size.z() / 2), c + V::UnitZ() * (size.z() / 2), r, m, 32));
  } else {
    obj.add(link, make_box(c, size, m));
  }
  obj.links[link].gapart = PartClass::kSliderLid;
  obj.links[link].canonical = slider_lid_frame(slide);
  return link;
}

int add_hinge_handle(ArticulatedObject& obj, int parent, const V& a, const V& b, const V& lift, double reach,
                     double thick, double min_angle, double max_angle, int m, bool arc) {
  const V axis = (b - a).normalized();
  const V up = (lift - axis * axis.dot(lift)).normalized();
  const int link = obj.add_link(link_name(obj), parent, revolute(a, axis, min_angle, max_angle, 0.2));
  const V mid = (a + b) / 2;
  const double half = (b - a).norm() / 2;
  if (arc) {
    // A half-ellipse over the pivots, from a to b, rising `reach` above them.
    constexpr int kSegments = 10;
    V prev = a;
    for (int i = 1; i <= kSegments; ++i) {
      const double th = std::numbers::pi * i / kSegments;
      const V p = mid - axis * (half * std::cos(th)) + up * (reach * std::sin(th));
      obj.add(link, make_cylinder(prev, p, thick / 2, m, 8));
      prev = p;
    }
  } else {
    // A U: two uprights and a grip.
    const V ta = a + up * reach, tb = b + up * reach;
    obj.add(link, make_cylinder(a, ta, thick / 2, m, 10));
    obj.add(link, make_cylinder(b, tb, thick / 2, m, 10));
    obj.add(link, make_cylinder(ta, tb, thick * 0.7, m, 12));
  }
  obj.links[link].gapart = PartClass::kHingeHandle;
  obj.links[link].canonical = hinge_handle_frame(axis, up);
  return link;
}

}  // namespace dfgap::synth
