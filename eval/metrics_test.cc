#include "eval/metrics.h"

#include <cmath>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "common/angles.h"

namespace dfgap {
namespace {

// An arbitrary ground-truth orientation, so the tests do not pass only at the identity.
const Eigen::Matrix3d kRgt = rotation_about({0.3, -1.0, 0.5}, 73);

TEST(EvalMetrics, MaskIou) {
  cv::Mat a = cv::Mat::zeros(4, 4, CV_8U), b = cv::Mat::zeros(4, 4, CV_8U);
  a(cv::Rect(0, 0, 2, 2)) = 1;  // columns 0-1, rows 0-1: 4 pixels
  b(cv::Rect(1, 0, 2, 2)) = 1;  // columns 1-2, rows 0-1: 4 pixels
  // Intersection: column 1, rows 0-1 = 2 pixels; union 4 + 4 - 2 = 6; IoU 2/6.
  EXPECT_DOUBLE_EQ(mask_iou(a, b), 2.0 / 6.0);
  EXPECT_DOUBLE_EQ(mask_iou(a, a), 1.0);
  EXPECT_DOUBLE_EQ(mask_iou(a, cv::Mat::zeros(4, 4, CV_8U)), 0.0);
  EXPECT_DOUBLE_EQ(mask_iou(cv::Mat::zeros(4, 4, CV_8U), cv::Mat::zeros(4, 4, CV_8U)), 0.0);
}

TEST(EvalMetrics, ApOfAKnownRanking) {
  // One view, 3 ground-truth parts; predictions in score order TP, FP, TP.
  ClassCandidates v;
  v.num_gt = 3;
  v.scores = {0.9, 0.8, 0.7};
  v.iou = {{0.8, 0.0, 0.0}, {0.0, 0.1, 0.3}, {0.0, 0.6, 0.0}};
  const ClassAp a = class_average_precision(std::span(&v, 1), 0.5);
  // precision 1/1, 1/2, 2/3; recall 1/3, 1/3, 2/3.
  // Envelope from the right: 1, 2/3, 2/3. Recall steps: 0 -> 1/3 at 1, 1/3 -> 2/3 at 2/3,
  // 2/3 -> 1 at 0 (the sentinel). AP = 1/3 * 1 + 1/3 * 2/3 = 3/9 + 2/9 = 5/9.
  ASSERT_TRUE(a.ap.has_value());
  EXPECT_NEAR(*a.ap, 5.0 / 9.0, 1e-12);
  EXPECT_EQ(a.tp, 2);
  EXPECT_EQ(a.fp, 1);
  EXPECT_EQ(a.num_gt, 3);
  EXPECT_EQ(a.matched_gt[0], (std::vector<int>{0, -1, 1}));
  ASSERT_EQ(a.precision.size(), 3u);
  EXPECT_DOUBLE_EQ(a.precision[1], 0.5);
  EXPECT_DOUBLE_EQ(a.recall[2], 2.0 / 3.0);
  // At IoU 0.75 only the first is a TP: precision 1, 1/2, 1/3; recall 1/3 each; AP = 1/3.
  EXPECT_NEAR(*class_average_precision(std::span(&v, 1), 0.75).ap, 1.0 / 3.0, 1e-12);
}

TEST(EvalMetrics, VocApUsesThePrecisionEnvelope) {
  // TP, FP, TP, TP over 3 GT: precision 1, 1/2, 2/3, 3/4; recall 1/3, 1/3, 2/3, 1.
  // Envelope from the right: 1, 3/4, 3/4, 3/4. AP = 1/3 * 1 + 1/3 * 3/4 + 1/3 * 3/4 = 5/6
  // (the raw precision would give 1/3 + 2/9 + 1/4 = 29/36).
  const std::vector<double> recall{1.0 / 3, 1.0 / 3, 2.0 / 3, 1.0}, precision{1.0, 0.5, 2.0 / 3, 0.75};
  EXPECT_NEAR(voc_average_precision(recall, precision), 5.0 / 6.0, 1e-12);
  EXPECT_EQ(voc_average_precision({}, {}), 0.0);
}

TEST(EvalMetrics, GreedyMatchTakesTheBestStillUnmatchedGroundTruth) {
  ClassCandidates v;
  v.num_gt = 2;
  v.scores = {0.9, 0.8};
  // The first takes GT 1 (0.7 > 0.6); the second's best, GT 1 (0.9), is taken, so it gets GT 0
  // at 0.55, still a TP at 0.5: both TP, AP 1. At 0.6 the second is an FP:
  // precision 1, 1/2; recall 1/2, 1/2; AP = 1/2.
  v.iou = {{0.6, 0.7}, {0.55, 0.9}};
  const ClassAp a = class_average_precision(std::span(&v, 1), 0.5);
  EXPECT_EQ(a.matched_gt[0], (std::vector<int>{1, 0}));
  EXPECT_DOUBLE_EQ(*a.ap, 1.0);
  EXPECT_DOUBLE_EQ(*class_average_precision(std::span(&v, 1), 0.6).ap, 0.5);
}

TEST(EvalMetrics, EqualScoresKeepViewOrderThenPartOrder) {
  // Two views with one GT each; each has one prediction at score 0.5. View "fp" misses, "tp" hits.
  ClassCandidates fp{{0.5}, {{0.0}}, 1}, tp{{0.5}, {{0.9}}, 1};
  // fp first: ranked FP, TP -> precision 0, 1/2; recall 0, 1/2; envelope 1/2, 1/2;
  // AP = (1/2 - 0) * 1/2 = 1/4.
  const std::vector<ClassCandidates> fp_first{fp, tp}, tp_first{tp, fp};
  EXPECT_DOUBLE_EQ(*class_average_precision(fp_first, 0.5).ap, 0.25);
  // tp first: ranked TP, FP -> precision 1, 1/2; recall 1/2, 1/2; AP = 1/2 * 1 = 1/2.
  EXPECT_DOUBLE_EQ(*class_average_precision(tp_first, 0.5).ap, 0.5);

  // Within one view: two equal-score predictions on one GT; the earlier part takes it even though
  // the later one overlaps more.
  ClassCandidates one{{0.5, 0.5}, {{0.6}, {0.9}}, 1};
  const ClassAp a = class_average_precision(std::span(&one, 1), 0.5);
  EXPECT_EQ(a.matched_gt[0], (std::vector<int>{0, -1}));
}

TEST(EvalMetrics, NoPredictionsIsZeroAndNoGroundTruthIsUndefined) {
  ClassCandidates missed{{}, {}, 2};
  const ClassAp a = class_average_precision(std::span(&missed, 1), 0.5);
  ASSERT_TRUE(a.ap.has_value());
  EXPECT_EQ(*a.ap, 0.0);
  EXPECT_EQ(a.num_gt, 2);

  ClassCandidates no_gt{{0.9}, {{}}, 0};
  const ClassAp b = class_average_precision(std::span(&no_gt, 1), 0.5);
  EXPECT_FALSE(b.ap.has_value());
  EXPECT_EQ(b.fp, 1);
  EXPECT_FALSE(class_average_precision({}, 0.5).ap.has_value());
}

TEST(EvalMetrics, IouThresholds) {
  EXPECT_EQ(iou_threshold(0), 0.5);
  EXPECT_EQ(iou_threshold(5), 0.75);
  EXPECT_EQ(iou_threshold(9), 0.95);
  EXPECT_EQ(iou_threshold(4), 0.7);  // 70/100, not 0.5 + 4 * 0.05 = 0.7000000000000001
}

TEST(EvalMetrics, RotationErrorHonoursSymmetry) {
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(), Z = Eigen::Vector3d::UnitZ();
  // Flipping the part 180 deg about its own z: R_pred = R_gt * Rz(180).
  const Eigen::Matrix3d flip_z = kRgt * rotation_about(Z, 180);
  EXPECT_NEAR(rotation_error_deg(flip_z, kRgt, PartClass::kLineFixedHandle), 0.0, 1e-6);
  EXPECT_NEAR(rotation_error_deg(flip_z, kRgt, PartClass::kHingeHandle), 0.0, 1e-6);
  EXPECT_NEAR(rotation_error_deg(flip_z, kRgt, PartClass::kSliderDrawer), 180.0, 1e-6);
  EXPECT_NEAR(rotation_error_deg(kRgt * rotation_about(Y, 180), kRgt, PartClass::kHingeDoor), 0.0, 1e-6);
  EXPECT_NEAR(rotation_error_deg(kRgt * rotation_about(Y, 180), kRgt, PartClass::kHingeLid), 0.0, 1e-6);
  // Knob: z -> -z (180 about x) is in its set; 15 deg about z is halfway between 0 and 30.
  EXPECT_NEAR(rotation_error_deg(kRgt * rotation_about(X, 180), kRgt, PartClass::kHingeKnob), 0.0, 1e-6);
  EXPECT_NEAR(rotation_error_deg(kRgt * rotation_about(Z, 15), kRgt, PartClass::kHingeKnob), 15.0, 1e-6);
  EXPECT_NEAR(rotation_error_deg(kRgt * rotation_about(Z, 40), kRgt, PartClass::kSliderButton), 10.0, 1e-6);
  // No symmetry helps a tilt about x by 10 deg.
  EXPECT_NEAR(rotation_error_deg(kRgt * rotation_about(X, 10), kRgt, PartClass::kLineFixedHandle), 10.0, 1e-6);
  EXPECT_NEAR(rotation_error_deg(kRgt, kRgt, PartClass::kSliderDrawer), 0.0, 1e-6);
}

TEST(EvalMetrics, TranslationErrorsBothWays) {
  Eigen::Matrix3d K;
  K << 600, 0, 320, 0, 400, 240, 0, 0, 1;
  // Lateral offset (3, 4) cm at depth 2 m: 3D error sqrt(3^2 + 4^2) = 5 cm.
  // Paper: du = 600 * (0.13 - 0.10) / 2 = 9 px, dv = 400 * (-0.16 + 0.20) / 2 = 8 px;
  // 2 m * sqrt((9/600)^2 + (8/400)^2) = 2 * sqrt(0.015^2 + 0.02^2) = 2 * 0.025 m = 5 cm.
  const Eigen::Vector3d gt(0.10, -0.20, 2.0), lateral(0.13, -0.16, 2.0);
  EXPECT_NEAR(translation_error_3d_cm(lateral, gt), 5.0, 1e-9);
  EXPECT_NEAR(translation_error_paper_cm(lateral, gt, K), 5.0, 1e-9);
  // 50 cm too far along the ray's depth: 3D error 50 cm. Paper: u_pred = 600 * 0.1 / 2.5 = 24,
  // u_gt = 600 * 0.1 / 2 = 30 -> du = -6 px; v_pred = 400 * -0.2 / 2.5 = -32, v_gt = -40 -> dv = 8;
  // 2 * sqrt((6/600)^2 + (8/400)^2) = 2 * sqrt(0.0001 + 0.0004) = 2 * 0.0223607 = 4.47214 cm.
  const Eigen::Vector3d deeper(0.10, -0.20, 2.5);
  EXPECT_NEAR(translation_error_3d_cm(deeper, gt), 50.0, 1e-9);
  EXPECT_NEAR(translation_error_paper_cm(deeper, gt, K), 200.0 * std::sqrt(0.0005), 1e-9);
  // Straight along the optical axis the image does not see the offset at all.
  EXPECT_NEAR(translation_error_paper_cm({0, 0, 3.0}, {0, 0, 2.0}, K), 0.0, 1e-12);
  // Behind the camera: no projection, the 3D error stands in.
  EXPECT_NEAR(translation_error_paper_cm({0.1, -0.2, -1.0}, gt, K), 300.0, 1e-9);
}

}  // namespace
}  // namespace dfgap
