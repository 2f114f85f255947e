#include "dataset/gapart.h"

#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

namespace dfgap {
namespace {

struct ClassInfo {
  std::string_view name;
  std::string_view short_name;
  SymmetryType symmetry;
};

// Names and symmetry indices follow GAPartNet's info.py / gapartnet.yaml.
constexpr std::array<ClassInfo, kNumPartClasses> kClasses = {{
    {"line_fixed_handle", "Ln.F.Hl", SymmetryType::kFlipZ},
    {"round_fixed_handle", "Rd.F.Hl", SymmetryType::kRotZ12},
    {"slider_button", "Sd.Bn", SymmetryType::kRotZ12},
    {"hinge_door", "Hg.Dr", SymmetryType::kFlipY},
    {"slider_drawer", "Sd.Dw", SymmetryType::kNone},
    {"slider_lid", "Sd.Ld", SymmetryType::kRotZ12},
    {"hinge_lid", "Hg.Ld", SymmetryType::kFlipY},
    {"hinge_knob", "Hg.Kb", SymmetryType::kRotZ12FlipZ},
    {"hinge_handle", "Hg.Hl", SymmetryType::kFlipZ},
}};

// Modelled on GAPartNet's split: categories of its seen list train, those of its unseen list
// are held out entirely.
constexpr std::array<ObjectCategory, 24> kCategories = {{
    {"StorageFurniture", true, true},
    {"Microwave", true, true},
    {"Dishwasher", true, true},
    {"WashingMachine", true, true},
    {"Box", true, true},
    {"Remote", true, true},
    {"Bucket", true, true},
    {"Toilet", true, true},
    {"CoffeeMachine", true, true},
    {"TrashCan", false, true},
    {"Safe", false, true},
    {"KitchenPot", false, true},
    {"Table", false, true},
    {"Refrigerator", false, true},
    {"Suitcase", false, true},
    {"Oven", false, true},
    {"Toaster", true, false},
    {"Keyboard", true, false},
    {"Printer", true, false},
    {"Camera", true, false},
    {"Drawer", true, false},
    {"Laptop", false, false},
    {"Phone", false, false},
    {"Door", false, false},
}};

constexpr std::array<PartClass, kNumPartClasses> kPaperOrder = {
    PartClass::kLineFixedHandle, PartClass::kRoundFixedHandle, PartClass::kHingeHandle,
    PartClass::kHingeLid,        PartClass::kSliderLid,        PartClass::kSliderButton,
    PartClass::kSliderDrawer,    PartClass::kHingeDoor,        PartClass::kHingeKnob};

Eigen::Matrix3d rot(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

std::vector<Eigen::Matrix3d> make_set(SymmetryType t) {
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(),
                        Z = Eigen::Vector3d::UnitZ();
  const double pi = std::numbers::pi;
  std::vector<Eigen::Matrix3d> s{Eigen::Matrix3d::Identity()};
  switch (t) {
    case SymmetryType::kNone:
      break;
    case SymmetryType::kFlipZ:
      s.push_back(rot(Z, pi));
      break;
    case SymmetryType::kFlipY:
      s.push_back(rot(Y, pi));
      break;
    case SymmetryType::kRotZ12:
    case SymmetryType::kRotZ12FlipZ:
      for (int k = 1; k < 12; ++k) s.push_back(rot(Z, k * pi / 6));
      if (t == SymmetryType::kRotZ12FlipZ)
        for (int k = 0; k < 12; ++k) s.push_back(rot(Z, k * pi / 6) * rot(X, pi));
      break;
  }
  return s;
}

}  // namespace

std::string_view part_class_name(PartClass c) { return kClasses[static_cast<int>(c)].name; }
std::string_view part_class_short(PartClass c) { return kClasses[static_cast<int>(c)].short_name; }

std::optional<PartClass> part_class_from_name(std::string_view name) {
  for (int i = 0; i < kNumPartClasses; ++i)
    if (kClasses[i].name == name) return static_cast<PartClass>(i);
  if (name == "revolute_handle") return PartClass::kHingeHandle;
  return std::nullopt;
}

std::optional<PartClass> part_class_from_index(int index) {
  if (index < 0 || index >= kNumPartClasses) return std::nullopt;
  return static_cast<PartClass>(index);
}

SymmetryType symmetry_of(PartClass c) { return kClasses[static_cast<int>(c)].symmetry; }

const std::vector<Eigen::Matrix3d>& symmetry_set(SymmetryType t) {
  static const std::array<std::vector<Eigen::Matrix3d>, 5> sets = {
      make_set(SymmetryType::kNone), make_set(SymmetryType::kFlipZ), make_set(SymmetryType::kFlipY),
      make_set(SymmetryType::kRotZ12), make_set(SymmetryType::kRotZ12FlipZ)};
  return sets[static_cast<int>(t)];
}

std::span<const ObjectCategory> object_categories() { return kCategories; }

std::span<const PartClass> paper_class_order() { return kPaperOrder; }

std::optional<ObjectCategory> find_category(std::string_view name) {
  for (const auto& c : kCategories)
    if (c.name == name) return c;
  return std::nullopt;
}

}  // namespace dfgap
