#include "dataset/gapart.h"

#include <cmath>

#include <gtest/gtest.h>

namespace dfgap {
namespace {

TEST(GAPart, NamesRoundTrip) {
  for (int i = 0; i < kNumPartClasses; ++i) {
    auto c = static_cast<PartClass>(i);
    EXPECT_EQ(part_class_from_name(part_class_name(c)), c);
  }
  EXPECT_EQ(part_class_from_name("revolute_handle"), PartClass::kHingeHandle);
  EXPECT_FALSE(part_class_from_name("door"));
  EXPECT_FALSE(part_class_from_index(9));
  EXPECT_FALSE(part_class_from_index(-1));
}

TEST(GAPart, SymmetrySetsFollowGAPartNet) {
  EXPECT_EQ(symmetry_set(symmetry_of(PartClass::kSliderDrawer)).size(), 1u);
  EXPECT_EQ(symmetry_set(symmetry_of(PartClass::kLineFixedHandle)).size(), 2u);
  EXPECT_EQ(symmetry_set(symmetry_of(PartClass::kHingeHandle)).size(), 2u);
  EXPECT_EQ(symmetry_set(symmetry_of(PartClass::kHingeDoor)).size(), 2u);
  EXPECT_EQ(symmetry_set(symmetry_of(PartClass::kSliderButton)).size(), 12u);
  EXPECT_EQ(symmetry_set(symmetry_of(PartClass::kHingeKnob)).size(), 24u);
  for (int t = 0; t < 5; ++t)
    for (const auto& S : symmetry_set(static_cast<SymmetryType>(t))) {
      EXPECT_NEAR((S.transpose() * S - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
      EXPECT_NEAR(S.determinant(), 1, 1e-12);
    }
  // The knob's flips send z to -z; the button's rotations keep z.
  int flips = 0;
  for (const auto& S : symmetry_set(SymmetryType::kRotZ12FlipZ)) flips += S(2, 2) < 0;
  EXPECT_EQ(flips, 12);
  const auto& flip_y = symmetry_set(SymmetryType::kFlipY)[1];
  EXPECT_NEAR(flip_y(1, 1), 1, 1e-12);
  EXPECT_NEAR(flip_y(0, 0), -1, 1e-12);
}

TEST(GAPart, SplitHasEnoughSeenAndUnseen) {
  int seen = 0, unseen = 0;
  for (const auto& c : object_categories())
    if (c.generated) (c.seen ? seen : unseen)++;
  EXPECT_GE(seen, 8);
  EXPECT_GE(unseen, 4);
  EXPECT_GE(seen + unseen, 12);
  EXPECT_EQ(object_categories().size(), 24u);  // GAPartNet's 27 less its three duplicate names
  ASSERT_TRUE(find_category("Safe"));
  EXPECT_FALSE(find_category("Safe")->seen);
  EXPECT_TRUE(find_category("Microwave")->seen);
}

}  // namespace
}  // namespace dfgap
