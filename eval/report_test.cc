#include "eval/report.h"

#include <gtest/gtest.h>

namespace dfgap {
namespace {

// A hand-filled result: seen has two views and only doors (AP50 0.9, the other nine thresholds
// 0.5, so AP = (0.9 + 9 * 0.5) / 10 = 0.54); unseen has no views.
EvaluationResult sample() {
  EvaluationResult r;
  r.seen.name = "seen";
  r.unseen.name = "unseen";
  r.all.name = "all";
  r.seen.num_views = r.all.num_views = 2;
  for (GroupResult* g : {&r.seen, &r.all}) {
    ClassResult& door = g->classes[static_cast<int>(PartClass::kHingeDoor)];
    door.num_gt = 4;
    door.ap.fill(0.5);
    door.ap[0] = 0.9;
    door.pose.pairs = 2;
    door.pose.rotation_deg = {12.25, 10.0};
    door.pose.translation_paper_cm = {1.5, 1.0};
    door.pose.translation_3d_cm = {3.25, 3.0};
    door.curves = {{0.5, {0.5, 1.0}, {1.0, 0.8}}, {0.75, {0.25}, {0.5}}};
    g->ap50 = 0.9;
    g->ap = door.ap_mean();
    g->rotation_deg = 12.25;
    g->translation_paper_cm = 1.5;
    g->translation_3d_cm = 3.25;
  }
  return r;
}

TEST(EvalReport, FormatsCells) {
  EXPECT_EQ(format_cell(std::nullopt), "-");
  EXPECT_EQ(format_cell(85.185185), "85.19");
  EXPECT_EQ(format_cell(0.0), "0.00");
}

TEST(EvalReport, Table1HasThePaperColumnsAndPercentAp50) {
  const std::string t = table1_markdown(sample());
  EXPECT_EQ(t,
            "| Split | Ln.F.Hl | Rd.F.Hl | Hg.Hl | Hg.Ld | Sd.Ld | Sd.Bn | Sd.Dw | Hg.Dr | Hg.Kb | Avg.AP | Avg.AP50 |\n"
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n"
            "| Seen | - | - | - | - | - | - | - | 90.00 | - | 54.00 | 90.00 |\n"
            "| Unseen | - | - | - | - | - | - | - | - | - | - | - |\n");
}

TEST(EvalReport, Table2HasRotationAndBothTranslations) {
  const std::string t = table2_markdown(sample());
  EXPECT_NE(t.find("| Metric | Ln.F.Hl |"), std::string::npos);
  EXPECT_NE(t.find("| Hg.Kb | Avg |\n"), std::string::npos);
  EXPECT_NE(t.find("| Seen Rotation (deg) | - | - | - | - | - | - | - | 12.25 | - | 12.25 |\n"), std::string::npos) << t;
  EXPECT_NE(t.find("| Seen Translation (cm) | - | - | - | - | - | - | - | 1.50 | - | 1.50 |\n"), std::string::npos) << t;
  EXPECT_NE(t.find("| Seen Translation 3D (cm) | - | - | - | - | - | - | - | 3.25 | - | 3.25 |\n"), std::string::npos) << t;
  EXPECT_NE(t.find("| Unseen Translation 3D (cm) | - | - | - | - | - | - | - | - | - | - |\n"), std::string::npos) << t;
  EXPECT_NE(markdown_report(sample()).find("Views: 2 seen, 0 unseen."), std::string::npos);
}

TEST(EvalReport, JsonHoldsEverythingWithNullForUndefined) {
  const auto j = result_json(sample());
  const auto& door = j["groups"]["seen"]["classes"]["hinge_door"];
  EXPECT_DOUBLE_EQ(door["ap50"].get<double>(), 90.0);
  EXPECT_DOUBLE_EQ(door["ap"].get<double>(), 54.0);
  EXPECT_EQ(door["ap_per_threshold"].size(), 10u);
  EXPECT_EQ(door["short"], "Hg.Dr");
  EXPECT_EQ(door["num_gt"], 4);
  EXPECT_DOUBLE_EQ(door["pose"]["rotation_deg"]["median"].get<double>(), 10.0);
  EXPECT_EQ(door["pr_curves"][1]["iou_threshold"], 0.75);
  EXPECT_TRUE(j["groups"]["seen"]["classes"]["hinge_knob"]["ap50"].is_null());
  EXPECT_TRUE(j["groups"]["seen"]["classes"]["hinge_knob"]["pose"]["rotation_deg"].is_null());
  EXPECT_TRUE(j["groups"]["unseen"]["ap50"].is_null());
  EXPECT_EQ(j["groups"]["unseen"]["views"], 0);
  EXPECT_DOUBLE_EQ(j["groups"]["all"]["translation_3d_cm"].get<double>(), 3.25);
  EXPECT_EQ(j["iou_thresholds"].size(), 10u);
}

}  // namespace
}  // namespace dfgap
