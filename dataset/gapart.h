#pragma once
// The GAPart vocabulary shared by the benchmark, the evaluator, training and the product:
// the nine part classes (renderer indexing 0-8), their symmetry sets and the object
// categories with their seen / unseen split.
#include <array>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include <Eigen/Dense>

namespace dfgap {

enum class PartClass : int {
  kLineFixedHandle = 0,
  kRoundFixedHandle = 1,
  kSliderButton = 2,
  kHingeDoor = 3,
  kSliderDrawer = 4,
  kSliderLid = 5,
  kHingeLid = 6,
  kHingeKnob = 7,
  kHingeHandle = 8,  // "revolute_handle" in the network's ids
};
inline constexpr int kNumPartClasses = 9;

// Values of semantic_segmentation / instance_segmentation pixels that are not a GAPart. These are
// what GAPartNet's renderer writes (its comment says the opposite; the code is what the data holds).
inline constexpr int kPixelBackground = -1;  // no geometry hit (depth 0)
inline constexpr int kPixelObjectBody = -2;  // object surface that belongs to no GAPart

std::string_view part_class_name(PartClass c);   // "line_fixed_handle", ...
std::string_view part_class_short(PartClass c);  // the paper's table headers: "Ln.F.Hl", ...
std::optional<PartClass> part_class_from_name(std::string_view name);
std::optional<PartClass> part_class_from_index(int index);

enum class SymmetryType : int {
  kNone = 0,         // identity
  kFlipZ = 1,        // identity + 180 deg about z
  kFlipY = 2,        // identity + 180 deg about y
  kRotZ12 = 3,       // 12 rotations about z in 30 deg steps
  kRotZ12FlipZ = 4,  // kRotZ12 plus the 12 that send z to -z
};
SymmetryType symmetry_of(PartClass c);
// The rotations S (in the part frame) under which the part looks the same: error is measured
// against R_gt * S for the best S.
const std::vector<Eigen::Matrix3d>& symmetry_set(SymmetryType t);

struct ObjectCategory {
  std::string_view name;
  bool seen;       // seen categories train; unseen ones are only ever in test-unseen
  bool generated;  // built by dfgap-synth (the rest are GAPartNet's, for real renders)
};
std::span<const ObjectCategory> object_categories();
std::optional<ObjectCategory> find_category(std::string_view name);
// The paper's table column order: Ln.F.Hl, Rd.F.Hl, Hg.Hl, Hg.Ld, Sd.Ld, Sd.Bn, Sd.Dw, Hg.Dr, Hg.Kb.
std::span<const PartClass> paper_class_order();

}  // namespace dfgap
