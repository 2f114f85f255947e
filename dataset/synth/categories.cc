#include "dataset/synth/categories.h"

#include <array>
#include <cmath>
#include <functional>
#include <string>

#include "common/angles.h"
#include "dataset/synth/parts.h"

namespace dfgap::synth {
namespace {

using V = Eigen::Vector3d;
const V kFront(-1, 0, 0);  // the object's front faces world -x
const V kUp(0, 0, 1);
const V kLeft(0, 1, 0);  // the viewer's left when facing the front

// A handle for a door or drawer front at surface point p: line (vertical or horizontal) or round.
void add_front_handle(ArticulatedObject& o, Rng& rng, int parent, const V& p, const V& long_axis, double size,
                      const Palette& pal, double round_probability = 0.3) {
  if (rng.chance(round_probability))
    add_round_handle(o, parent, p, kFront, size * rng.uniform(0.06, 0.1), pal.handle);
  else
    add_line_handle(o, parent, p, kFront, long_axis, size * rng.uniform(0.25, 0.6), size * rng.uniform(0.025, 0.04),
                    pal.handle, rng.chance(0.7));
}

// A side-hinged door filling a front opening [y0, y1] x [z0, z1] of a body whose front is at x0.
int add_side_door(ArticulatedObject& o, Rng& rng, int parent, double x0, double y0, double y1, double z0, double z1,
                  double t, bool hinge_left, const Palette& pal, int material, double handle_probability = 0.9) {
  const double gap = 0.004;
  const V c(x0 - t / 2, (y0 + y1) / 2, (z0 + z1) / 2);
  const V size(t, y1 - y0 - gap, z1 - z0 - gap);
  const double hinge_y = hinge_left ? y1 : y0;
  const int door = add_hinged_panel(o, parent, PartClass::kHingeDoor, c, size, V(x0 - t, hinge_y, c.z()), kUp, kFront,
                                    radians(rng.uniform(70, 120)), material);
  if (rng.chance(handle_probability)) {
    const double w = y1 - y0, free_y = hinge_left ? y0 + w * 0.12 : y1 - w * 0.12;
    const double hz = rng.chance(0.7) ? c.z() : z0 + (z1 - z0) * rng.uniform(0.55, 0.8);
    add_front_handle(o, rng, door, V(x0 - t, free_y, hz), kUp, std::min(w, z1 - z0), pal);
  }
  return door;
}

// A door hinged along its bottom edge (dishwashers, ovens), handle along the top.
int add_drop_door(ArticulatedObject& o, Rng& rng, int parent, double x0, double y0, double y1, double z0, double z1,
                  double t, const Palette& pal, bool window) {
  const V c(x0 - t / 2, (y0 + y1) / 2, (z0 + z1) / 2);
  const V size(t, y1 - y0 - 0.004, z1 - z0 - 0.004);
  const int door = add_hinged_panel(o, parent, PartClass::kHingeDoor, c, size, V(x0 - t, c.y(), z0), kLeft, kFront,
                                    radians(rng.uniform(60, 90)), pal.panel);
  if (window)
    o.add(door, make_box(c + kFront * (t / 2 + 0.002) + kUp * ((z1 - z0) * 0.05),
                         V(0.004, (y1 - y0) * 0.7, (z1 - z0) * 0.45), pal.glass));
  if (rng.chance(0.85))
    add_line_handle(o, door, V(x0 - t, c.y(), z1 - (z1 - z0) * 0.08), kFront, kLeft, (y1 - y0) * rng.uniform(0.5, 0.8),
                    (z1 - z0) * 0.035, pal.handle, true);
  return door;
}

// A row or grid of buttons on a face with outward normal n, spread along u and v around c.
void add_button_grid(ArticulatedObject& o, Rng& rng, int parent, const V& c, const V& n, const V& u, const V& v,
                     double extent_u, double extent_v, int rows, int cols, double size, const Palette& pal) {
  const bool round = rng.chance(0.5);
  for (int r = 0; r < rows; ++r)
    for (int k = 0; k < cols; ++k) {
      const double fu = cols == 1 ? 0 : (k / double(cols - 1) - 0.5) * extent_u;
      const double fv = rows == 1 ? 0 : (r / double(rows - 1) - 0.5) * extent_v;
      add_button(o, parent, c + u * fu + v * fv, n, size, pal.button, round);
    }
}

ArticulatedObject storage_furniture(Rng& rng) {
  ArticulatedObject o;
  const bool wooden = rng.chance(0.5);
  Palette pal = make_palette(o, rng, wooden);
  const double W = rng.uniform(0.5, 1.6), D = rng.uniform(0.35, 0.6), H = rng.uniform(0.5, 1.9), t = 0.02;
  const double plinth = rng.chance(0.5) ? rng.uniform(0.03, 0.1) : 0.0;
  add_shell(o, 0, V(0, 0, plinth + H / 2), V(D, W, H), kFront, t, pal.body);
  if (plinth > 0) o.add(0, make_box(V(0.02, 0, plinth / 2), V(D - 0.04, W - 0.04, plinth), pal.accent));
  const int cols = std::clamp(static_cast<int>(W / rng.uniform(0.4, 0.7)) + 1, 1, 3);
  const int rows = std::clamp(static_cast<int>(H / rng.uniform(0.3, 0.6)), 1, 4);
  const double x0 = -D / 2, cw = (W - 2 * t) / cols, rh = (H - 2 * t) / rows;
  for (int c = 0; c < cols; ++c) {
    const double y1 = W / 2 - t - c * cw, y0 = y1 - cw;
    if (c > 0) o.add(0, make_box(V(0, y1, plinth + H / 2), V(D - t, t, H - 2 * t), pal.body));
    const double column_kind = rng.uniform();
    for (int r = 0; r < rows; ++r) {
      const double z0 = plinth + t + r * rh, z1 = z0 + rh;
      if (r > 0) o.add(0, make_box(V(0, (y0 + y1) / 2, z0), V(D - t, cw, t), pal.interior));
      const double kind = column_kind < 0.35 ? 0.1 : column_kind < 0.7 ? 0.9 : rng.uniform();
      if (kind < 0.45) {
        add_side_door(o, rng, 0, x0, y0, y1, z0, z1, t, rng.chance(0.5), pal, pal.panel);
      } else if (kind < 0.92) {
        const int drawer = add_drawer(o, 0, V(x0 - t / 2, (y0 + y1) / 2, (z0 + z1) / 2),
                                      V(t, cw - 0.006, rh - 0.006), D * 0.85, kFront, D * rng.uniform(0.5, 0.8),
                                      pal.panel, pal.interior);
        add_front_handle(o, rng, drawer, V(x0 - t, (y0 + y1) / 2, z0 + rh * rng.uniform(0.5, 0.75)), kLeft,
                         std::min(cw, rh), pal);
      }  // else an open shelf
    }
  }
  return o;
}

ArticulatedObject microwave(Rng& rng) {
  ArticulatedObject o;
  Palette pal = make_palette(o, rng);
  const double W = rng.uniform(0.45, 0.62), D = rng.uniform(0.3, 0.42), H = rng.uniform(0.25, 0.36), t = 0.02;
  add_shell(o, 0, V(0, 0, H / 2), V(D, W, H), kFront, t, pal.body);
  const double f = rng.uniform(0.66, 0.78), split = W / 2 - f * W;
  const double x0 = -D / 2;
  // Control panel on the viewer's right.
  o.add(0, make_box(V(x0 + t / 2, (split - W / 2) / 2, H / 2), V(t, W / 2 + split, H - 0.002), pal.accent));
  const int door = add_hinged_panel(o, 0, PartClass::kHingeDoor, V(x0 - t / 2, (W / 2 + split) / 2, H / 2),
                                    V(t, W / 2 - split - 0.004, H - 0.004), V(x0 - t, W / 2, H / 2), kUp, kFront,
                                    radians(rng.uniform(80, 110)), pal.panel);
  o.add(door, make_box(V(x0 - t - 0.001, (W / 2 + split) / 2 + 0.02, H / 2), V(0.003, (W / 2 - split) * 0.6, H * 0.6),
                       pal.glass));
  if (rng.chance(0.6))
    add_line_handle(o, door, V(x0 - t, split + 0.035, H / 2), kFront, kUp, H * rng.uniform(0.5, 0.8), 0.012,
                    pal.handle, rng.chance(0.5));
  const double pw = W / 2 + split, pc = (split - W / 2) / 2;
  const int rows = rng.integer(2, 5), cols = rng.integer(1, 3);
  const int knobs = rng.integer(0, 2);
  const double top = H * (knobs > 0 ? 0.78 : 0.6);
  add_button_grid(o, rng, 0, V(x0, pc, top), kFront, kLeft, kUp, pw * 0.55, H * 0.35, rows, cols,
                  std::min(pw / (cols + 1.5), H / (rows * 2.2 + 2)), pal);
  for (int k = 0; k < knobs; ++k)
    add_knob(o, 0, V(x0, pc, H * (knobs == 1 ? 0.25 : 0.18 + 0.2 * k)), kFront, std::min(pw * 0.22, H * 0.09), pal.knob);
  return o;
}

ArticulatedObject dishwasher(Rng& rng) {
  ArticulatedObject o;
  Palette pal = make_palette(o, rng);
  const double W = rng.uniform(0.55, 0.65), D = rng.uniform(0.55, 0.65), H = rng.uniform(0.78, 0.9), t = 0.03;
  add_shell(o, 0, V(0, 0, H / 2), V(D, W, H), kFront, t, pal.body);
  const double strip = rng.uniform(0.06, 0.12), x0 = -D / 2;
  o.add(0, make_box(V(x0 + t / 2, 0, H - strip / 2), V(t, W, strip), pal.accent));
  o.add(0, make_box(V(0.05, 0, H * 0.45), V(D * 0.6, W * 0.85, 0.01), pal.interior));  // a rack
  add_drop_door(o, rng, 0, x0, -W / 2, W / 2, 0.02, H - strip, t, pal, false);
  add_button_grid(o, rng, 0, V(x0, -W * 0.25, H - strip / 2), kFront, kLeft, kUp, W * 0.3, 0, 1, rng.integer(2, 6),
                  strip * 0.45, pal);
  return o;
}

ArticulatedObject washing_machine(Rng& rng) {
  ArticulatedObject o;
  Palette pal = make_palette(o, rng);
  const double W = rng.uniform(0.55, 0.65), D = rng.uniform(0.5, 0.65), H = rng.uniform(0.8, 0.9);
  const double strip = rng.uniform(0.1, 0.16), x0 = -D / 2;
  if (rng.chance(0.7)) {
    // Front loader: a round door over the drum.
    o.add(0, make_box(V(0, 0, H / 2), V(D, W, H), pal.body));
    const double r = std::min(W, H - strip) * rng.uniform(0.32, 0.42);
    const V dc(x0, 0, (H - strip) * 0.52);
    o.add(0, make_cylinder(dc - kFront * 0.001, dc + kFront * 0.004, r * 0.92, pal.interior, 32));
    const double tk = 0.04;
    const V c = dc + kFront * (0.004 + tk / 2);
    const int door = add_hinged_panel(o, 0, PartClass::kHingeDoor, c, V(tk, 2 * r, 2 * r), V(c.x() - tk / 2, r, c.z()),
                                      kUp, kFront, radians(rng.uniform(70, 110)), pal.panel);
    o.links[door].mesh = make_cylinder(c - kFront * (tk / 2), c + kFront * (tk / 2), r, pal.panel, 36);
    o.add(door, make_cylinder(c + kFront * (tk / 2), c + kFront * (tk / 2 + 0.006), r * 0.7, pal.glass, 32));
    o.add(0, make_box(V(x0 - 0.005, 0, H - strip / 2), V(0.01, W, strip), pal.accent));
    const int knobs = rng.integer(1, 2);
    for (int k = 0; k < knobs; ++k)
      add_knob(o, 0, V(x0 - 0.01, W * (k == 0 ? 0.3 : -0.3), H - strip / 2), kFront, strip * 0.3, pal.knob);
    add_button_grid(o, rng, 0, V(x0 - 0.01, knobs == 1 ? -W * 0.15 : 0.0, H - strip / 2), kFront, kLeft, kUp, W * 0.25,
                    0, 1, rng.integer(2, 5), strip * 0.28, pal);
  } else {
    // Top loader: a lid on top, controls on a back riser.
    const double t = 0.03;
    add_shell(o, 0, V(0, 0, H / 2), V(D, W, H), kUp, t, pal.body);
    o.add(0, make_box(V(D / 2 - 0.05, 0, H + strip / 2), V(0.1, W, strip), pal.accent));
    add_hinged_panel(o, 0, PartClass::kHingeLid, V(-0.05, 0, H + 0.01), V(D - 0.1, W - 0.02, 0.02),
                     V(D / 2 - 0.1, 0, H + 0.02), kLeft, kUp, radians(rng.uniform(70, 100)), pal.panel);
    add_knob(o, 0, V(D / 2 - 0.1, W * 0.3, H + strip / 2), kFront, strip * 0.3, pal.knob);
    add_button_grid(o, rng, 0, V(D / 2 - 0.1, -W * 0.1, H + strip / 2), kFront, kLeft, kUp, W * 0.3, 0, 1,
                    rng.integer(2, 4), strip * 0.3, pal);
  }
  return o;
}

ArticulatedObject box(Rng& rng) {
  ArticulatedObject o;
  Palette pal = make_palette(o, rng, rng.chance(0.4));
  const double W = rng.uniform(0.2, 0.6), D = rng.uniform(0.15, 0.5), H = rng.uniform(0.1, 0.4);
  const double t = std::min({W, D, H}) * 0.06;
  add_shell(o, 0, V(0, 0, H / 2), V(D, W, H), kUp, t, pal.body);
  int lid;
  if (rng.chance(0.7)) {
    lid = add_hinged_panel(o, 0, PartClass::kHingeLid, V(0, 0, H + t / 2), V(D, W, t), V(D / 2, 0, H + t), kLeft, kUp,
                           radians(rng.uniform(60, 130)), pal.panel);
    if (rng.chance(0.4)) add_round_handle(o, lid, V(-D * 0.35, 0, H + t), kUp, std::min(W, D) * 0.07, pal.handle);
  } else {
    // A lid sitting in the opening that lifts out along its outward normal, as every slider lid
    // does here (a sideways slide would put +z in the lid's plane, which a closed lid cannot show).
    lid = add_slider_lid(o, 0, V(0, 0, H - t / 2), V(D - 2 * t, W - 2 * t, t * 0.8), kUp, H * rng.uniform(0.3, 0.8),
                         pal.panel, false);
    if (rng.chance(0.4)) add_round_handle(o, lid, V(0, -W * 0.35, H), kUp, std::min(W, D) * 0.06, pal.handle);
  }
  return o;
}

ArticulatedObject remote(Rng& rng) {
  ArticulatedObject o;
  Palette pal = make_palette(o, rng);
  pal.body = o.add_material(plastic_material(rng, rng.chance(0.7)));
  const double L = rng.uniform(0.15, 0.25), Wd = rng.uniform(0.04, 0.065), H = rng.uniform(0.015, 0.028);
  o.add(0, make_box(V(0, 0, H / 2), V(L, Wd, H), pal.body));
  const int rows = rng.integer(3, 7), cols = rng.integer(2, 3);
  const double size = std::min(Wd / (cols + 1.2), L * 0.7 / (rows * 1.6));
  add_button_grid(o, rng, 0, V(L * 0.08, 0, H), kUp, kLeft, V(1, 0, 0), Wd * 0.55, L * 0.55, rows, cols, size, pal);
  add_button(o, 0, V(-L * 0.4, 0, H), kUp, size * 1.2, pal.accent, true);  // power
  return o;
}

ArticulatedObject bucket(Rng& rng) {
  ArticulatedObject o;
  Palette pal = make_palette(o, rng);
  pal.body = o.add_material(rng.chance(0.5) ? metal_material(rng) : plastic_material(rng));
  const double r = rng.uniform(0.11, 0.17), h = rng.uniform(0.2, 0.32);
  o.add(0, make_tube(V(0, 0, 0), V(0, 0, h), r, 0.008, pal.body, 32));
  o.add(0, make_cylinder(V(0, 0, 0), V(0, 0, 0.01), r, pal.body, 32));
  const double pz = h * 0.92;
  o.add(0, make_box(V(0, r + 0.006, pz), V(0.03, 0.012, 0.03), pal.accent));
  o.add(0, make_box(V(0, -r - 0.006, pz), V(0.03, 0.012, 0.03), pal.accent));
  add_hinge_handle(o, 0, V(0, r + 0.012, pz), V(0, -r - 0.012, pz), kUp, r * rng.uniform(0.7, 1.1), 0.008,
                   radians(-80), radians(80), pal.handle, true);
  return o;
}

ArticulatedObject toilet(Rng& rng) {
  ArticulatedObject o;
  Palette pal = make_palette(o, rng);
  pal.body = o.add_material(plastic_material(rng));
  o.materials[pal.body].albedo = Eigen::Vector3f::Constant(static_cast<float>(rng.uniform(0.7, 0.9)));
  const double W = rng.uniform(0.35, 0.42), L = rng.uniform(0.5, 0.65), Hb = rng.uniform(0.36, 0.42);
  o.add(0, make_box(V(-0.05, 0, Hb * 0.4), V(L * 0.45, W * 0.55, Hb * 0.8), pal.body));  // pedestal
  add_shell(o, 0, V(-0.06, 0, Hb * 0.85), V(L * 0.75, W, Hb * 0.3), kUp, 0.03, pal.body);  // bowl
  const double tank_d = rng.uniform(0.15, 0.22), tank_h = rng.uniform(0.3, 0.4), tx = L * 0.35;
  o.add(0, make_box(V(tx, 0, Hb + tank_h / 2 - 0.05), V(tank_d, W * 1.05, tank_h), pal.body));
  const double lid_x0 = -0.06 - L * 0.375, lid_x1 = tx - tank_d / 2 - 0.005;
  add_hinged_panel(o, 0, PartClass::kHingeLid, V((lid_x0 + lid_x1) / 2, 0, Hb + 0.012),
                   V(lid_x1 - lid_x0, W * 0.98, 0.022), V(lid_x1, 0, Hb + 0.023), kLeft, kUp, radians(rng.uniform(60, 100)),
                   pal.panel);
  const double tank_top = Hb + tank_h - 0.05;
  if (rng.chance(0.6))
    add_button(o, 0, V(tx, 0, tank_top), kUp, tank_d * 0.35, pal.button, true);
  else
    add_line_handle(o, 0, V(tx - tank_d / 2, W * 0.3, tank_top - 0.06), kFront, kLeft, W * 0.18, 0.012, pal.handle, false);
  return o;
}

ArticulatedObject coffee_machine(Rng& rng) {
  ArticulatedObject o;
  Palette pal = make_palette(o, rng);
  const double W = rng.uniform(0.2, 0.35), D = rng.uniform(0.3, 0.42), H = rng.uniform(0.3, 0.45);
  const double x0 = -D / 2;
  o.add(0, make_box(V(0.03, 0, H / 2), V(D - 0.06, W, H), pal.body));
  o.add(0, make_box(V(x0 + 0.05, 0, 0.015), V(0.1, W * 0.8, 0.03), pal.accent));  // drip tray
  o.add(0, make_box(V(x0 + 0.05, 0, H * 0.78), V(0.1, W, H * 0.2), pal.body));  // head
  const double tank_w = W * 0.8, tank_d = D * 0.45, lid_t = 0.012;
  o.add(0, make_box(V(D * 0.22, 0, H + 0.04), V(tank_d, tank_w, 0.08), pal.glass));  // water tank
  if (rng.chance(0.6))
    add_slider_lid(o, 0, V(D * 0.22, 0, H + 0.08 + lid_t / 2), V(tank_d, tank_w, lid_t), kUp, rng.uniform(0.02, 0.1),
                   pal.panel, false);
  else
    add_hinged_panel(o, 0, PartClass::kHingeLid, V(D * 0.22, 0, H + 0.08 + lid_t / 2), V(tank_d, tank_w, lid_t),
                     V(D * 0.22 + tank_d / 2, 0, H + 0.08 + lid_t), kLeft, kUp, radians(rng.uniform(60, 110)), pal.panel);
  const double face = x0;
  add_button_grid(o, rng, 0, V(face, 0, H * 0.78), kFront, kLeft, kUp, W * 0.6, H * 0.08, rng.integer(1, 2),
                  rng.integer(2, 4), std::min(W, H) * 0.08, pal);
  if (rng.chance(0.6)) add_knob(o, 0, V(0.05, -W / 2, H * 0.6), -kLeft, std::min(D, H) * 0.07, pal.knob);
  return o;
}

ArticulatedObject trash_can(Rng& rng) {
  ArticulatedObject o;
  Palette pal = make_palette(o, rng);
  pal.body = o.add_material(rng.chance(0.5) ? metal_material(rng) : plastic_material(rng));
  const bool round = rng.chance(0.5);
  const double r = rng.uniform(0.13, 0.2), h = rng.uniform(0.3, 0.6), t = 0.012;
  if (round) {
    o.add(0, make_tube(V(0, 0, 0), V(0, 0, h), r, t, pal.body, 32));
    o.add(0, make_cylinder(V(0, 0, 0), V(0, 0, 0.01), r, pal.body, 32));
  } else {
    add_shell(o, 0, V(0, 0, h / 2), V(2 * r, 2 * r, h), kUp, t, pal.body);
  }
  if (rng.chance(0.6)) {
    const int lid = add_hinged_panel(o, 0, PartClass::kHingeLid, V(0, 0, h + 0.01), V(2 * r, 2 * r, 0.02),
                                     V(r, 0, h + 0.02), kLeft, kUp, radians(rng.uniform(50, 100)), pal.panel);
    if (round) o.links[lid].mesh = make_cylinder(V(0, 0, h), V(0, 0, h + 0.02), r * 1.02, pal.panel, 32);
    if (rng.chance(0.4)) add_line_handle(o, lid, V(-r * 0.6, 0, h + 0.02), kUp, kLeft, r * 0.5, 0.012, pal.handle, true);
  } else {
    const int lid = add_slider_lid(o, 0, V(0, 0, h + 0.01), V(2 * r * 1.02, 2 * r * 1.02, 0.02), kUp,
                                   rng.uniform(0.03, 0.15), pal.panel, round);
    if (rng.chance(0.6)) add_round_handle(o, lid, V(0, 0, h + 0.02), kUp, r * 0.15, pal.handle);
  }
  return o;
}

ArticulatedObject safe(Rng& rng) {
  ArticulatedObject o;
  Palette pal = make_palette(o, rng);
  pal.body = o.add_material(metal_material(rng));
  o.materials[pal.body].albedo *= 0.6f;
  pal.panel = pal.body;
  const double S = rng.uniform(0.3, 0.7), W = S * rng.uniform(0.8, 1.2), H = S * rng.uniform(0.8, 1.3);
  const double t = 0.04, x0 = -S / 2;
  add_shell(o, 0, V(0, 0, H / 2), V(S, W, H), kFront, t, pal.body);
  o.add(0, make_box(V(0, 0, H / 2), V(S - t, W - t, 0.01), pal.interior));
  const bool hinge_left = rng.chance(0.5);
  const int door = add_side_door(o, rng, 0, x0, -W / 2 + 0.005, W / 2 - 0.005, 0.005, H - 0.005, 0.06, hinge_left,
                                 pal, pal.panel, 0.0);
  const double side = hinge_left ? -1 : 1;
  add_knob(o, door, V(x0 - 0.06, side * W * 0.05, H * 0.6), kFront, std::min(W, H) * 0.08, pal.knob);
  add_line_handle(o, door, V(x0 - 0.06, side * W * 0.05, H * 0.35), kFront, kLeft, W * 0.2, 0.015, pal.handle, true);
  if (rng.chance(0.5))
    add_button_grid(o, rng, door, V(x0 - 0.06, -side * W * 0.25, H * 0.55), kFront, kLeft, kUp, W * 0.12, H * 0.2, 4, 3,
                    std::min(W, H) * 0.03, pal);
  return o;
}

ArticulatedObject kitchen_pot(Rng& rng) {
  ArticulatedObject o;
  Palette pal = make_palette(o, rng);
  pal.body = o.add_material(metal_material(rng));
  const double r = rng.uniform(0.1, 0.16), h = rng.uniform(0.08, 0.18);
  o.add(0, make_tube(V(0, 0, 0), V(0, 0, h), r, 0.005, pal.body, 36));
  o.add(0, make_cylinder(V(0, 0, 0), V(0, 0, 0.006), r, pal.body, 36));
  const int lid = add_slider_lid(o, 0, V(0, 0, h + 0.005), V(2 * r * 1.02, 2 * r * 1.02, 0.01), kUp,
                                 rng.uniform(0.03, 0.12), rng.chance(0.5) ? pal.glass : pal.body, true);
  if (rng.chance(0.5))
    add_round_handle(o, lid, V(0, 0, h + 0.01), kUp, r * 0.14, pal.knob);
  else
    add_line_handle(o, lid, V(0, 0, h + 0.01), kUp, kLeft, r * 0.5, 0.012, pal.knob, true);
  for (int s = -1; s <= 1; s += 2)
    add_line_handle(o, 0, V(0, s * r, h * 0.8), V(0, s, 0), V(1, 0, 0), r * rng.uniform(0.5, 0.8), 0.012, pal.handle,
                    rng.chance(0.6));
  return o;
}

ArticulatedObject table(Rng& rng) {
  ArticulatedObject o;
  Palette pal = make_palette(o, rng, rng.chance(0.7));
  const double W = rng.uniform(0.8, 1.6), D = rng.uniform(0.5, 0.9), H = rng.uniform(0.7, 0.8), t = 0.03;
  o.add(0, make_box(V(0, 0, H - t / 2), V(D, W, t), pal.body));
  const double leg = rng.uniform(0.04, 0.07);
  for (int i = -1; i <= 1; i += 2)
    for (int k = -1; k <= 1; k += 2)
      o.add(0, make_box(V(i * (D / 2 - leg), k * (W / 2 - leg), (H - t) / 2), V(leg, leg, H - t), pal.body));
  const double apron = rng.uniform(0.1, 0.18), x0 = -D / 2 + leg * 0.5;
  const int drawers = rng.integer(1, 3);
  const double span = W - 4 * leg, dw = span / drawers;
  add_shell(o, 0, V(0.0, 0, H - t - apron / 2), V(D - leg, span, apron), kFront, 0.015, pal.interior);
  for (int d = 0; d < drawers; ++d) {
    const double yc = span / 2 - dw * (d + 0.5);
    const int dr = add_drawer(o, 0, V(x0 - 0.01, yc, H - t - apron / 2), V(0.02, dw - 0.01, apron - 0.01), D * 0.7,
                              kFront, D * rng.uniform(0.3, 0.6), pal.panel, pal.interior);
    add_front_handle(o, rng, dr, V(x0 - 0.02, yc, H - t - apron / 2), kLeft, std::min(dw, apron * 3), pal, 0.4);
  }
  return o;
}

ArticulatedObject refrigerator(Rng& rng) {
  ArticulatedObject o;
  Palette pal = make_palette(o, rng);
  const double W = rng.uniform(0.6, 0.9), D = rng.uniform(0.6, 0.75), H = rng.uniform(1.5, 1.9), t = 0.04;
  add_shell(o, 0, V(0, 0, H / 2), V(D, W, H), kFront, t, pal.body);
  for (int s = 1; s <= 3; ++s) o.add(0, make_box(V(0.02, 0, H * s / 4.0), V(D * 0.8, W - 2 * t, 0.01), pal.interior));
  const double x0 = -D / 2, dt = 0.05;
  const double layout = rng.uniform();
  if (layout < 0.3) {
    add_side_door(o, rng, 0, x0, -W / 2, W / 2, 0, H, dt, rng.chance(0.5), pal, pal.panel, 1.0);
  } else if (layout < 0.7) {
    const double split = H * rng.uniform(0.6, 0.72);
    const bool hl = rng.chance(0.5);
    add_side_door(o, rng, 0, x0, -W / 2, W / 2, 0, split, dt, hl, pal, pal.panel, 1.0);
    add_side_door(o, rng, 0, x0, -W / 2, W / 2, split, H, dt, hl, pal, pal.panel, 1.0);
  } else {
    const double split = W * rng.uniform(-0.1, 0.1);
    add_side_door(o, rng, 0, x0, split, W / 2, 0, H, dt, true, pal, pal.panel, 1.0);
    add_side_door(o, rng, 0, x0, -W / 2, split, 0, H, dt, false, pal, pal.panel, 1.0);
  }
  return o;
}

// Standing on its end, as GAPartNet's suitcases stand: the front shell is the lid, hinged on a
// side edge, and the carrying handle on top lifts up as a bucket's does, so every carrying handle
// reaches up at rest (it used to stick out of the front wall of a suitcase lying flat).
ArticulatedObject suitcase(Rng& rng) {
  ArticulatedObject o;
  Palette pal = make_palette(o, rng);
  pal.body = o.add_material(rng.chance(0.5) ? plastic_material(rng) : rubber_material(rng));
  pal.panel = pal.body;
  const double L = rng.uniform(0.5, 0.75), Wd = rng.uniform(0.35, 0.5), h = rng.uniform(0.08, 0.13);
  // The back shell, h deep behind x = 0 and open to the front; the lid, 0.8 h deep, in front.
  add_shell(o, 0, V(h / 2, 0, L / 2), V(h, Wd, L), kFront, 0.015, pal.body);
  const double hinge_y = rng.chance(0.5) ? Wd / 2 : -Wd / 2;
  add_hinged_panel(o, 0, PartClass::kHingeLid, V(-h * 0.4, 0, L / 2), V(h * 0.8, Wd, L), V(0, hinge_y, L / 2), kUp,
                   kFront, radians(rng.uniform(40, 110)), pal.panel);
  const double px = h * 0.3, py = Wd * rng.uniform(0.15, 0.22);
  for (int s = -1; s <= 1; s += 2) o.add(0, make_box(V(px, s * py, L + 0.005), V(0.03, 0.02, 0.01), pal.accent));
  add_hinge_handle(o, 0, V(px, py, L + 0.01), V(px, -py, L + 0.01), kUp, h * 0.6, 0.014, radians(-85), radians(85),
                   pal.accent, false);
  if (rng.chance(0.5))
    add_line_handle(o, 0, V(h * 0.5, Wd / 2, L * 0.5), kLeft, kUp, L * 0.3, 0.012, pal.accent, true);
  return o;
}

ArticulatedObject oven(Rng& rng) {
  ArticulatedObject o;
  Palette pal = make_palette(o, rng);
  const double W = rng.uniform(0.55, 0.76), D = rng.uniform(0.55, 0.65), H = rng.uniform(0.6, 0.9), t = 0.03;
  add_shell(o, 0, V(0, 0, H / 2), V(D, W, H), kFront, t, pal.body);
  o.add(0, make_box(V(0.02, 0, H * 0.35), V(D * 0.8, W - 2 * t, 0.01), pal.interior));
  const double strip = H * rng.uniform(0.14, 0.22), x0 = -D / 2;
  o.add(0, make_box(V(x0 + t / 2, 0, H - strip / 2), V(t, W, strip), pal.accent));
  add_drop_door(o, rng, 0, x0, -W / 2, W / 2, 0.02, H - strip, t, pal, true);
  const int knobs = rng.integer(2, 6);
  for (int k = 0; k < knobs; ++k)
    add_knob(o, 0, V(x0, W * 0.4 - W * 0.8 * (k + 0.5) / knobs, H - strip / 2), kFront, strip * 0.25, pal.knob);
  if (rng.chance(0.4)) add_button(o, 0, V(x0, -W * 0.45, H - strip * 0.75), kFront, strip * 0.15, pal.button, true);
  return o;
}

using Builder = ArticulatedObject (*)(Rng&);
struct Entry {
  std::string_view name;
  Builder build;
};
constexpr std::array<Entry, 16> kBuilders = {{
    {"StorageFurniture", storage_furniture},
    {"Microwave", microwave},
    {"Dishwasher", dishwasher},
    {"WashingMachine", washing_machine},
    {"Box", box},
    {"Remote", remote},
    {"Bucket", bucket},
    {"Toilet", toilet},
    {"CoffeeMachine", coffee_machine},
    {"TrashCan", trash_can},
    {"Safe", safe},
    {"KitchenPot", kitchen_pot},
    {"Table", table},
    {"Refrigerator", refrigerator},
    {"Suitcase", suitcase},
    {"Oven", oven},
}};

constexpr std::array<std::string_view, 16> kNames = [] {
  std::array<std::string_view, 16> n{};
  for (size_t i = 0; i < kBuilders.size(); ++i) n[i] = kBuilders[i].name;
  return n;
}();

}  // namespace

std::span<const std::string_view> buildable_categories() { return kNames; }

Result<ArticulatedObject> build_object(std::string_view category, Rng& rng) {
  for (const auto& e : kBuilders)
    if (e.name == category) {
      ArticulatedObject o = e.build(rng);
      o.category = std::string(category);
      return o;
    }
  return Error{"no generator for object category '" + std::string(category) + "'"};
}

}  // namespace dfgap::synth
