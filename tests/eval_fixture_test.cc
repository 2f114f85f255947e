// The evaluator on the committed fixture: its ground truth scores perfectly, and a perturbed copy
// gives the numbers worked out by hand below.
#include <filesystem>
#include <numbers>

#include <gtest/gtest.h>

#include "eval/evaluator.h"

namespace fs = std::filesystem;

namespace dfgap {
namespace {

std::vector<fs::path> test_splits() {
  const char* src = std::getenv("DFGAP_SOURCE_DIR");
  const fs::path root = fs::path(src ? src : ".") / "tests/fixtures/tiny";
  return {root / "test-seen", root / "test-unseen"};
}

PredictedPart* find_part(std::vector<ViewPrediction>& views, const std::string& view, PartClass cls, int nth = 0) {
  for (auto& v : views)
    if (v.name == view)
      for (auto& p : v.parts)
        if (p.cls == cls && nth-- == 0) return &p;
  return nullptr;
}

TEST(EvalFixture, GroundTruthAgainstItselfIsPerfect) {
  const auto dirs = test_splits();
  auto preds = ground_truth_predictions(dirs);
  ASSERT_TRUE(preds) << preds.error().message;
  auto r = evaluate_splits(dirs, *preds);
  ASSERT_TRUE(r) << r.error().message;
  for (const GroupResult* g : {&r->seen, &r->unseen, &r->all}) {
    EXPECT_DOUBLE_EQ(*g->ap50, 1.0) << g->name;
    EXPECT_DOUBLE_EQ(*g->ap, 1.0) << g->name;
    EXPECT_DOUBLE_EQ(*g->rotation_deg, 0.0) << g->name;
    EXPECT_DOUBLE_EQ(*g->translation_3d_cm, 0.0) << g->name;
    EXPECT_DOUBLE_EQ(*g->translation_paper_cm, 0.0) << g->name;
  }
}

// Fixture content: test-seen holds Box_200000_0_{0,1}, each a hinge_lid and a round_fixed_handle;
// test-unseen holds KitchenPot_300000_0_{0,1}, each a slider_lid, a round_fixed_handle and two
// line_fixed_handles.
TEST(EvalFixture, PerturbedCopyGivesHandComputedNumbers) {
  const auto dirs = test_splits();
  auto preds = ground_truth_predictions(dirs);
  ASSERT_TRUE(preds) << preds.error().message;
  auto& p = *preds;

  // 1. One hinge lid turned 10 deg about its z axis: error 10 (its flip about y is 180 away).
  PredictedPart* lid0 = find_part(p, "Box_200000_0_0", PartClass::kHingeLid);
  ASSERT_TRUE(lid0 && lid0->pose);
  lid0->pose->R = lid0->pose->R * Eigen::AngleAxisd(10 * std::numbers::pi / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  // 2. The other hinge lid moved 2 cm along the camera's x: 2 cm in 3D, and 2 cm the paper's way
  //    (pixel offset fx * 0.02 / z, lifted back with the same z).
  PredictedPart* lid1 = find_part(p, "Box_200000_0_1", PartClass::kHingeLid);
  ASSERT_TRUE(lid1 && lid1->pose);
  lid1->pose->t.x() += 0.02;
  // 3. One of the two seen round handles dropped: recall tops at 1/2 with precision 1, AP = 0.5.
  for (auto& v : p)
    if (v.name == "Box_200000_0_0")
      std::erase_if(v.parts, [](const PredictedPart& q) { return q.cls == PartClass::kRoundFixedHandle; });
  // 4. A false line_fixed_handle ranked above the four true ones (scores 0.95 vs 0.9), its mask the
  //    slider lid's, which overlaps no handle. Ranked: FP, TP, TP, TP, TP; precision 0, 1/2, 2/3,
  //    3/4, 4/5 at recall 0, 1/4, 1/2, 3/4, 1; envelope 4/5 throughout: AP = 4 * 1/4 * 4/5 = 0.8.
  for (auto& v : p)
    for (auto& q : v.parts)
      if (q.cls == PartClass::kLineFixedHandle) q.score = 0.9;
  PredictedPart* pot_lid = find_part(p, "KitchenPot_300000_0_0", PartClass::kSliderLid);
  ASSERT_TRUE(pot_lid);
  PredictedPart fake = *pot_lid;
  fake.cls = PartClass::kLineFixedHandle;
  fake.score = 0.95;
  for (auto& v : p)
    if (v.name == "KitchenPot_300000_0_0") v.parts.push_back(fake);

  auto r = evaluate_splits(dirs, p);
  ASSERT_TRUE(r) << r.error().message;
  const auto& seen = r->seen.classes;
  const auto& unseen = r->unseen.classes;
  auto idx = [](PartClass c) { return static_cast<int>(c); };

  EXPECT_NEAR(*seen[idx(PartClass::kHingeLid)].ap50(), 1.0, 1e-12);
  EXPECT_NEAR(seen[idx(PartClass::kHingeLid)].pose.rotation_deg.mean, 5.0, 1e-6);  // (10 + 0) / 2
  EXPECT_NEAR(seen[idx(PartClass::kHingeLid)].pose.translation_3d_cm.mean, 1.0, 1e-6);  // (0 + 2) / 2
  EXPECT_NEAR(seen[idx(PartClass::kHingeLid)].pose.translation_paper_cm.mean, 1.0, 1e-6);
  EXPECT_NEAR(*seen[idx(PartClass::kRoundFixedHandle)].ap50(), 0.5, 1e-12);
  EXPECT_NEAR(*seen[idx(PartClass::kRoundFixedHandle)].ap_mean(), 0.5, 1e-12);
  EXPECT_NEAR(*r->seen.ap50, 0.75, 1e-12);  // (1 + 0.5) / 2
  EXPECT_NEAR(*r->seen.rotation_deg, 2.5, 1e-6);  // mean of hinge_lid 5 and round handle 0

  EXPECT_NEAR(*unseen[idx(PartClass::kLineFixedHandle)].ap50(), 0.8, 1e-12);
  EXPECT_EQ(unseen[idx(PartClass::kLineFixedHandle)].fp[0], 1);
  EXPECT_NEAR(*unseen[idx(PartClass::kSliderLid)].ap50(), 1.0, 1e-12);
  EXPECT_NEAR(*r->unseen.ap50, (1.0 + 1.0 + 0.8) / 3, 1e-12);
  EXPECT_NEAR(*r->unseen.rotation_deg, 0.0, 1e-9);
  EXPECT_FALSE(unseen[idx(PartClass::kHingeDoor)].ap50());  // no ground truth: undefined
}

}  // namespace
}  // namespace dfgap
