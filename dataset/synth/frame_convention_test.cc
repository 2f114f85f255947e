// Every GAPart of every category carries the frame docs/dataset.md's frame table promises, checked
// on the geometry itself (rays cast through the rest-pose meshes, the joints, the part's box), so a
// category whose design hides its frame (a lid sliding in its own plane, a handle whose +z is not
// where its grip is) fails here whatever its frame helper computes.
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "dataset/gapart.h"
#include "dataset/synth/categories.h"

namespace dfgap::synth {
namespace {

using V = Eigen::Vector3d;
constexpr int kObjectsPerCategory = 40;
constexpr double kCos = 0.999;  // "parallel": within 2.6 degrees

// The classes each category builds (categories.cc); the test fails if a draw never shows one, so
// no class of a category goes unchecked.
const std::map<std::string, std::set<PartClass>>& expected_classes() {
  using P = PartClass;
  static const std::map<std::string, std::set<PartClass>> m = {
      {"StorageFurniture", {P::kHingeDoor, P::kSliderDrawer, P::kLineFixedHandle, P::kRoundFixedHandle}},
      {"Microwave", {P::kHingeDoor, P::kLineFixedHandle, P::kSliderButton, P::kHingeKnob}},
      {"Dishwasher", {P::kHingeDoor, P::kLineFixedHandle, P::kSliderButton}},
      {"WashingMachine", {P::kHingeDoor, P::kHingeLid, P::kSliderButton, P::kHingeKnob}},
      {"Box", {P::kHingeLid, P::kSliderLid, P::kRoundFixedHandle}},
      {"Remote", {P::kSliderButton}},
      {"Bucket", {P::kHingeHandle}},
      {"Toilet", {P::kHingeLid, P::kSliderButton, P::kLineFixedHandle}},
      {"CoffeeMachine", {P::kSliderLid, P::kHingeLid, P::kSliderButton, P::kHingeKnob}},
      {"TrashCan", {P::kHingeLid, P::kSliderLid, P::kLineFixedHandle, P::kRoundFixedHandle}},
      {"Safe", {P::kHingeDoor, P::kHingeKnob, P::kLineFixedHandle, P::kSliderButton}},
      {"KitchenPot", {P::kSliderLid, P::kRoundFixedHandle, P::kLineFixedHandle}},
      {"Table", {P::kSliderDrawer, P::kLineFixedHandle, P::kRoundFixedHandle}},
      {"Refrigerator", {P::kHingeDoor, P::kLineFixedHandle, P::kRoundFixedHandle}},
      {"Suitcase", {P::kHingeLid, P::kHingeHandle, P::kLineFixedHandle}},
      {"Oven", {P::kHingeDoor, P::kLineFixedHandle, P::kHingeKnob, P::kSliderButton}},
  };
  return m;
}

// Links in the subtree of `root` (itself and everything it carries, such as a door's handle).
std::vector<bool> subtree(const ArticulatedObject& o, int root) {
  std::vector<bool> in(o.links.size(), false);
  in[root] = true;
  for (size_t i = 1; i < o.links.size(); ++i)
    if (o.links[i].parent >= 0 && in[o.links[i].parent]) in[i] = true;
  return in;
}

// The nearest hit (Moller-Trumbore, both sides) of a ray with the rest geometry of the links
// outside `skip`, or nothing.
std::optional<double> cast(const ArticulatedObject& o, const std::vector<bool>& skip, const V& from, const V& dir) {
  std::optional<double> best;
  for (size_t li = 0; li < o.links.size(); ++li) {
    if (skip[li]) continue;
    const Mesh& m = o.links[li].mesh;
    for (const auto& tri : m.triangles) {
      const V a = m.positions[tri[0]].cast<double>(), b = m.positions[tri[1]].cast<double>(),
              c = m.positions[tri[2]].cast<double>();
      const V e1 = b - a, e2 = c - a, p = dir.cross(e2);
      const double det = e1.dot(p);
      if (std::abs(det) < 1e-14) continue;
      const V s = from - a;
      const double u = s.dot(p) / det;
      if (u < 0 || u > 1) continue;
      const V q = s.cross(e1);
      const double v = dir.dot(q) / det;
      if (v < 0 || u + v > 1) continue;
      const double t = e2.dot(q) / det;
      if (t > 1e-6 && (!best || t < *best)) best = t;
    }
  }
  return best;
}

// Centre of a link's rest vertices (for a handle: where its grip is relative to its pivots).
V vertex_mean(const Link& l) {
  V sum = V::Zero();
  for (const auto& p : l.mesh.positions) sum += p.cast<double>();
  return sum / static_cast<double>(l.mesh.positions.size());
}

class Checker {
 public:
  Checker(const ArticulatedObject& o, int link) : o_(o), l_(o.links[link]), link_(link) {
    upright_suitcase_ = o.category == "Suitcase";
    box_ = fit_part_box(l_);
    x_ = l_.canonical.col(0);
    y_ = l_.canonical.col(1);
    z_ = l_.canonical.col(2);
  }

  // Failures of the table's rules for this part's class, one line each (empty when it conforms).
  std::vector<std::string> failures() {
    if ((l_.canonical.transpose() * l_.canonical - Eigen::Matrix3d::Identity()).norm() > 1e-9 ||
        l_.canonical.determinant() < 0.999)
      fail("frame is not a right-handed rotation");
    switch (*l_.gapart) {
      case PartClass::kHingeDoor:
      case PartClass::kHingeLid:
        check_panel();
        break;
      case PartClass::kSliderDrawer:
        joint(JointType::kPrismatic, x_, +1, "drawer pulls out along +x");
        outward(x_, "+x (pull-out)");
        if (z_.z() < kCos) fail("drawer +z is not world up");
        break;
      case PartClass::kSliderLid:
        joint(JointType::kPrismatic, z_, +1, "lid lifts along +z");
        outward(z_, "+z");
        thinnest_along_z();
        if (z_.z() < kCos) fail("closed lid +z is not world up (every lid here lies on top)");
        break;
      case PartClass::kSliderButton:
        joint(JointType::kPrismatic, z_, -1, "button is pressed along -z");
        outward(z_, "+z");
        down_y();
        break;
      case PartClass::kHingeKnob:
        joint(JointType::kRevolute, z_, 0, "knob turns about z");
        outward(z_, "+z");
        down_y();
        break;
      case PartClass::kRoundFixedHandle:
        joint(JointType::kFixed, z_, 0, "");
        outward(z_, "+z");
        down_y();
        break;
      case PartClass::kLineFixedHandle:
        joint(JointType::kFixed, z_, 0, "");
        outward(z_, "+z");
        if (box_.size.x() < box_.size.y() || box_.size.x() < box_.size.z()) fail("+x is not the handle's long axis");
        break;
      case PartClass::kHingeHandle:
        check_carrying_handle();
        break;
    }
    return failures_;
  }

 private:
  void fail(const std::string& why) {
    std::ostringstream s;
    s << part_class_name(*l_.gapart) << " " << l_.name << ": " << why << " (x " << x_.transpose() << ", y "
      << y_.transpose() << ", z " << z_.transpose() << ")";
    failures_.push_back(s.str());
  }

  // The joint type, and its axis along `axis` with `sign` (0: either sign).
  void joint(JointType type, const V& axis, int sign, const std::string& what) {
    if (l_.joint.type != type) return fail("wrong joint type for its class");
    if (type == JointType::kFixed) return;
    const double c = l_.joint.axis.dot(axis);
    if ((sign == 0 && std::abs(c) < kCos) || (sign != 0 && sign * c < kCos)) fail(what + ": joint axis disagrees");
  }

  // `dir` is the outward normal: nothing of the object lies ahead of the part, and the surface
  // it stands on (or the body it closes) lies behind it.
  void outward(const V& dir, const std::string& name) {
    const std::vector<bool> own = subtree(o_, link_);
    if (auto t = cast(o_, own, box_.center, dir)) fail(name + " is not outward: the object is " + std::to_string(*t) + " m ahead");
    if (!cast(o_, own, box_.center, -dir)) fail(name + " is not outward: nothing of the object behind the part");
  }

  void thinnest_along_z() {
    if (box_.size.z() > box_.size.x() || box_.size.z() > box_.size.y()) fail("+z is not the panel's thin axis (its normal)");
  }

  // GAPartNet's rule for buttons, knobs, round handles: +y world-down unless +z is vertical.
  void down_y() {
    if (std::abs(z_.z()) > kCos) return;
    if (y_.dot(V(0, 0, -1)) < kCos) fail("+y is not world-down");
  }

  // Doors and lids: +x the hinge, +z the closed panel's outward normal, +y from the hinge to the
  // free edge, and opening (+angle) swings the panel out along +z.
  void check_panel() {
    joint(JointType::kRevolute, x_, 0, "+x along the hinge");
    outward(z_, "+z");
    thinnest_along_z();
    const V h = l_.joint.origin, a = l_.joint.axis;
    const V r = box_.center - h - a * a.dot(box_.center - h);
    const V r_in_plane = r - z_ * z_.dot(r);  // the hinge line sits on the panel's outer face
    if (r_in_plane.normalized().dot(y_) < kCos) fail("+y does not point from the hinge to the free edge");
    if (a.cross(r).dot(z_) <= 0) fail("opening does not swing the panel out along +z");
    if (*l_.gapart != PartClass::kHingeLid) return;
    if (upright_suitcase_ && z_.dot(V(-1, 0, 0)) < kCos) fail("an upright suitcase's closed lid +z is not its front");
    if (!upright_suitcase_ && z_.z() < kCos) fail("closed lid +z is not world up");
  }

  // Carrying handles: +x the pivot axis, +z from the pivot line towards the grip.
  void check_carrying_handle() {
    joint(JointType::kRevolute, x_, 0, "+x along the pivots");
    const V h = l_.joint.origin, a = l_.joint.axis, m = vertex_mean(l_);
    const V r = m - h - a * a.dot(m - h);
    if (r.normalized().dot(z_) < kCos) fail("+z does not point from the pivots to the grip");
  }

  const ArticulatedObject& o_;
  const Link& l_;
  int link_;
  PartBox box_;
  V x_, y_, z_;
  bool upright_suitcase_ = false;  // its lid is its front shell (as in GAPartNet)
  std::vector<std::string> failures_;
};

TEST(FrameConvention, EveryPartOfEveryCategoryFollowsTheTable) {
  std::set<PartClass> all;
  int parts = 0;
  for (const auto& category : buildable_categories()) {
    const std::string name(category);
    ASSERT_TRUE(expected_classes().count(name)) << name << " has no row in this test";
    std::set<PartClass> seen;
    for (uint64_t seed = 0; seed < kObjectsPerCategory; ++seed) {
      Rng rng(seed);
      auto o = build_object(name, rng);
      ASSERT_TRUE(o) << o.error().message;
      for (size_t li = 1; li < o->links.size(); ++li) {
        if (!o->links[li].gapart) continue;
        seen.insert(*o->links[li].gapart);
        ++parts;
        for (const auto& f : Checker(*o, static_cast<int>(li)).failures())
          ADD_FAILURE() << name << " seed " << seed << ": " << f;
      }
    }
    EXPECT_EQ(seen, expected_classes().at(name)) << name << ": classes built differ from the expected ones";
    all.insert(seen.begin(), seen.end());
  }
  EXPECT_EQ(all.size(), static_cast<size_t>(kNumPartClasses));
  EXPECT_GT(parts, 2000);
}

}  // namespace
}  // namespace dfgap::synth
