#include "eval/evaluator.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "common/angles.h"

namespace dfgap {
namespace {

struct PartSpec {
  PartClass cls;
  cv::Rect rect;
  Eigen::Vector3d t;
};

// 20x20 views; part i paints instance id i over its rectangle, the rest is object body.
GtView make_view(const std::string& name, const std::string& category, const std::vector<PartSpec>& parts) {
  GtView v;
  v.name = name;
  v.category = category;
  v.camera.width = v.camera.height = 20;
  v.camera.K << 100, 0, 10, 0, 100, 10, 0, 0, 1;
  v.instance = cv::Mat(20, 20, CV_32S, cv::Scalar(kPixelObjectBody));
  for (size_t i = 0; i < parts.size(); ++i) {
    v.instance(parts[i].rect) = static_cast<int>(i);
    const double angle = 20.0 + 25.0 * static_cast<double>(i);
    v.parts.push_back({parts[i].cls, static_cast<int>(i), {rotation_about({1, 2, 3}, angle), parts[i].t}});
  }
  return v;
}

// Seen: A (StorageFurniture) door, line handle (14 px), drawer; B (Microwave) two drawers.
// Unseen: C (Safe) door, knob.
std::vector<GtView> ground_truth() {
  return {
      make_view("StorageFurniture_1_0_0", "StorageFurniture",
                {{PartClass::kHingeDoor, {0, 0, 10, 10}, {-0.05, -0.05, 1.2}},
                 {PartClass::kLineFixedHandle, {2, 12, 7, 2}, {-0.06, 0.03, 1.1}},
                 {PartClass::kSliderDrawer, {10, 15, 10, 5}, {0.05, 0.07, 1.5}}}),
      make_view("Microwave_2_0_0", "Microwave",
                {{PartClass::kSliderDrawer, {0, 0, 10, 10}, {-0.05, -0.05, 1.0}},
                 {PartClass::kSliderDrawer, {10, 10, 10, 10}, {0.05, 0.05, 1.0}}}),
      make_view("Safe_3_0_0", "Safe",
                {{PartClass::kHingeDoor, {2, 2, 16, 16}, {0.0, 0.0, 2.0}},
                 {PartClass::kHingeKnob, {18, 18, 2, 2}, {0.08, 0.08, 2.0}}}),
  };
}

std::vector<ViewPrediction> perfect(const std::vector<GtView>& gt) {
  std::vector<ViewPrediction> p;
  for (const auto& v : gt) p.push_back(prediction_from_ground_truth(v));
  return p;
}

Rle rect_mask(const cv::Rect& r) {
  cv::Mat m = cv::Mat::zeros(20, 20, CV_8U);
  m(r) = 1;
  return rle_encode(m);
}

int idx(PartClass c) { return static_cast<int>(c); }

TEST(Evaluator, GroundTruthAgainstItselfIsPerfect) {
  const auto gt = ground_truth();
  auto r = evaluate(gt, perfect(gt));
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->seen.num_views, 2);
  EXPECT_EQ(r->unseen.num_views, 1);
  EXPECT_EQ(r->all.num_views, 3);
  for (const GroupResult* g : {&r->seen, &r->unseen, &r->all}) {
    ASSERT_TRUE(g->ap50 && g->ap);
    EXPECT_DOUBLE_EQ(*g->ap50, 1.0) << g->name;
    EXPECT_DOUBLE_EQ(*g->ap, 1.0) << g->name;
    EXPECT_NEAR(*g->rotation_deg, 0.0, 1e-5) << g->name;
    EXPECT_NEAR(*g->translation_3d_cm, 0.0, 1e-9) << g->name;
    EXPECT_NEAR(*g->translation_paper_cm, 0.0, 1e-9) << g->name;
  }
  const ClassResult& drawers = r->seen.classes[idx(PartClass::kSliderDrawer)];
  EXPECT_EQ(drawers.num_gt, 3);
  EXPECT_EQ(drawers.tp[9], 3);
  EXPECT_EQ(drawers.pose.pairs, 3);
  EXPECT_FALSE(r->seen.classes[idx(PartClass::kHingeKnob)].ap50());  // only unseen has knobs
  EXPECT_FALSE(r->all.classes[idx(PartClass::kSliderButton)].ap50());
}

// From the perfect copy: A's door turned 10 deg about its x, A's handle mask one column short,
// A's drawer moved 2 cm along x, B's second drawer dropped, a false drawer in B at score 0.8,
// C's knob flipped z -> -z, a slider button in C (a class C has no ground truth of).
std::vector<ViewPrediction> perturbed(const std::vector<GtView>& gt) {
  auto p = perfect(gt);
  PredictedPart& door = p[0].parts[0];
  door.score = 0.95;
  door.pose->R = door.pose->R * rotation_about(Eigen::Vector3d::UnitX(), 10);
  p[0].parts[1].mask = rect_mask({2, 12, 6, 2});  // 12 of the 14 pixels: IoU 12/14 = 0.857
  PredictedPart& drawer = p[0].parts[2];
  drawer.score = 0.9;
  drawer.pose->t.x() += 0.02;
  p[1].parts[0].score = 0.6;
  p[1].parts.pop_back();
  p[1].parts.push_back({PartClass::kSliderDrawer, 0.8, rect_mask({10, 0, 10, 10}), std::nullopt, nullptr});
  PredictedPart& knob = p[2].parts[1];
  knob.pose->R = knob.pose->R * rotation_about(Eigen::Vector3d::UnitX(), 180);
  p[2].parts.push_back({PartClass::kSliderButton, 0.3, rect_mask({0, 0, 2, 2}), std::nullopt, nullptr});
  return p;
}

TEST(Evaluator, PerturbedPredictionsGiveHandComputedScores) {
  const auto gt = ground_truth();
  auto r = evaluate(gt, perturbed(gt));
  ASSERT_TRUE(r.ok()) << r.error().message;
  const GroupResult& seen = r->seen;

  // Seen drawers, 3 GT (A, B0, B1); ranked A 0.9 TP, B-false 0.8 FP, B0 0.6 TP -> precision 1,
  // 1/2, 2/3; recall 1/3, 1/3, 2/3; AP = 1/3 * 1 + 1/3 * 2/3 = 5/9 at every threshold (masks exact).
  const ClassResult& drawer = seen.classes[idx(PartClass::kSliderDrawer)];
  EXPECT_NEAR(*drawer.ap50(), 5.0 / 9.0, 1e-12);
  EXPECT_NEAR(*drawer.ap_mean(), 5.0 / 9.0, 1e-12);
  EXPECT_EQ(drawer.tp[0], 2);
  EXPECT_EQ(drawer.fp[0], 1);
  EXPECT_EQ(drawer.num_gt, 3);
  // Handle at IoU 0.857: TP at 0.50 ... 0.85 (8 thresholds), missed at 0.90 and 0.95: AP 8/10.
  const ClassResult& handle = seen.classes[idx(PartClass::kLineFixedHandle)];
  EXPECT_DOUBLE_EQ(*handle.ap[7], 1.0);
  EXPECT_DOUBLE_EQ(*handle.ap[8], 0.0);
  EXPECT_NEAR(*handle.ap_mean(), 0.8, 1e-12);
  EXPECT_DOUBLE_EQ(*seen.classes[idx(PartClass::kHingeDoor)].ap_mean(), 1.0);
  // AP50 = (door 1 + handle 1 + drawer 5/9) / 3 = 23/27 = 85.19 %.
  // AP = (1 + 4/5 + 5/9) / 3 = (45 + 36 + 25) / 45 / 3 = 106/135 = 78.52 %.
  EXPECT_NEAR(*seen.ap50, 23.0 / 27.0, 1e-12);
  EXPECT_NEAR(*seen.ap, 106.0 / 135.0, 1e-12);

  // Pose pairs at IoU 0.50: door 10 deg, 0 cm; handle 0, 0; drawers A (0 deg, 2 cm) and B0 (0, 0).
  const ClassResult& door = seen.classes[idx(PartClass::kHingeDoor)];
  EXPECT_EQ(door.pose.pairs, 1);
  EXPECT_NEAR(door.pose.rotation_deg.mean, 10.0, 1e-9);
  EXPECT_EQ(drawer.pose.pairs, 2);
  EXPECT_NEAR(drawer.pose.translation_3d_cm.mean, 1.0, 1e-9);    // (2 + 0) / 2
  EXPECT_NEAR(drawer.pose.translation_3d_cm.median, 1.0, 1e-9);  // even count: middle two averaged
  // A lateral 2 cm at equal depth: du = 100 * 0.02 / 1.5 px, lifted: 1.5 * du / 100 = 0.02 m.
  EXPECT_NEAR(drawer.pose.translation_paper_cm.mean, 1.0, 1e-9);
  EXPECT_NEAR(drawer.pose.rotation_deg.mean, 0.0, 1e-5);
  // Means over the three classes with pairs: rotation (10 + 0 + 0) / 3, translation (0 + 0 + 1) / 3.
  EXPECT_NEAR(*seen.rotation_deg, 10.0 / 3.0, 1e-5);
  EXPECT_NEAR(*seen.translation_3d_cm, 1.0 / 3.0, 1e-9);
  EXPECT_NEAR(*seen.translation_paper_cm, 1.0 / 3.0, 1e-9);

  // Unseen: door and knob perfect (the knob's flip is a symmetry); the slider button has no
  // ground truth, so its AP is undefined and left out of the means.
  const GroupResult& unseen = r->unseen;
  EXPECT_DOUBLE_EQ(*unseen.ap50, 1.0);
  EXPECT_DOUBLE_EQ(*unseen.ap, 1.0);
  EXPECT_NEAR(unseen.classes[idx(PartClass::kHingeKnob)].pose.rotation_deg.mean, 0.0, 1e-5);
  const ClassResult& button = unseen.classes[idx(PartClass::kSliderButton)];
  EXPECT_FALSE(button.ap50());
  EXPECT_EQ(button.num_pred, 1);
  EXPECT_EQ(button.fp[0], 1);

  // All: door (A, C) 1, handle 1, drawer 5/9, knob 1 -> AP50 (3 + 5/9) / 4 = 8/9;
  // AP (1 + 4/5 + 5/9 + 1) / 4 = 151/180; door rotation errors 10 and 0 -> mean 5, median 5.
  EXPECT_NEAR(*r->all.ap50, 8.0 / 9.0, 1e-12);
  EXPECT_NEAR(*r->all.ap, 151.0 / 180.0, 1e-12);
  EXPECT_NEAR(r->all.classes[idx(PartClass::kHingeDoor)].pose.rotation_deg.mean, 5.0, 1e-5);
  EXPECT_NEAR(r->all.classes[idx(PartClass::kHingeDoor)].pose.rotation_deg.median, 5.0, 1e-5);
  ASSERT_EQ(drawer.curves.size(), 2u);
  EXPECT_EQ(drawer.curves[1].iou_threshold, 0.75);
  EXPECT_EQ(drawer.curves[0].precision, (std::vector<double>{1.0, 0.5, 2.0 / 3.0}));
}

TEST(Evaluator, AViewWithoutPredictionsCountsAsMissed) {
  const auto gt = ground_truth();
  auto preds = perfect(gt);
  preds.pop_back();  // nothing for the unseen view
  auto r = evaluate(gt, preds);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_DOUBLE_EQ(*r->unseen.ap50, 0.0);
  EXPECT_FALSE(r->unseen.rotation_deg);  // no pairs at all
  EXPECT_DOUBLE_EQ(*r->seen.ap50, 1.0);
}

TEST(Evaluator, PosesAreOptional) {
  const auto gt = ground_truth();
  auto preds = perfect(gt);
  for (auto& v : preds)
    for (auto& p : v.parts) p.pose.reset();
  auto r = evaluate(gt, preds);
  ASSERT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(*r->all.ap50, 1.0);
  EXPECT_EQ(r->all.classes[idx(PartClass::kHingeDoor)].pose.pairs, 0);
  EXPECT_FALSE(r->all.rotation_deg);
}

TEST(Evaluator, BadInputIsAnErrorNamingIt) {
  const auto gt = ground_truth();
  auto preds = perfect(gt);
  preds[0].origin = "p.jsonl:1";
  preds[0].parts[0].mask = rle_encode(cv::Mat::zeros(10, 20, CV_8U));
  auto r = evaluate(gt, preds);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("p.jsonl:1: parts[0].mask.size: [10, 20] but view"), std::string::npos)
      << r.error().message;

  preds = perfect(gt);
  preds[1].name = "Nope_1_0_0";
  preds[1].origin = "p.jsonl:2";
  r = evaluate(gt, preds);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("p.jsonl:2.name: view 'Nope_1_0_0' is not in the ground truth"),
            std::string::npos)
      << r.error().message;

  auto odd = gt;
  odd[2].category = "Spaceship";
  r = evaluate(odd, perfect(odd));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("category 'Spaceship'"), std::string::npos) << r.error().message;

  auto twice = gt;
  twice.push_back(gt[0]);
  EXPECT_FALSE(evaluate(twice, {}).ok());
}

}  // namespace
}  // namespace dfgap
