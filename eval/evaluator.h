#pragma once
// Scores predictions against ground truth: per group (seen / unseen / all object categories) and
// per part class, mask AP at the ten IoU thresholds and pose errors over the IoU-0.50 matches.
// The core (Evaluator, evaluate) works on in-memory views; evaluate_splits reads split folders.
#include <array>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "common/result.h"
#include "dataset/gapart.h"
#include "dataset/view.h"
#include "eval/metrics.h"
#include "eval/prediction.h"

namespace dfgap {

struct GtPart {
  PartClass cls = PartClass::kLineFixedHandle;
  int instance_id = 0;  // its pixels' value in GtView::instance
  PartPose pose;        // camera frame
};

struct GtView {
  std::string name;
  std::string category;  // an object_categories() name; decides seen / unseen
  CameraModel camera;    // width, height and K are used
  cv::Mat instance;      // CV_32S, camera.height x camera.width
  std::vector<GtPart> parts;
};

GtView ground_truth_of(const View& view);
// The ground truth as a perfect prediction: score 1, the ground-truth mask and pose.
ViewPrediction prediction_from_ground_truth(const GtView& gt);

struct ErrorSummary {
  double mean = 0;
  double median = 0;
};

struct PoseErrors {
  int pairs = 0;  // IoU-0.50 true positives whose prediction has a pose; the rest is 0 when none
  ErrorSummary rotation_deg;
  ErrorSummary translation_paper_cm;
  ErrorSummary translation_3d_cm;
};

struct PrCurve {
  double iou_threshold = 0;
  std::vector<double> recall;     // one point per ranked prediction
  std::vector<double> precision;
};

struct ClassResult {
  int num_gt = 0;
  int num_pred = 0;
  std::array<std::optional<double>, kNumIouThresholds> ap{};  // fractions; nullopt: no ground truth
  std::array<int, kNumIouThresholds> tp{};
  std::array<int, kNumIouThresholds> fp{};
  PoseErrors pose;
  std::vector<PrCurve> curves;  // at IoU 0.50 and 0.75

  std::optional<double> ap50() const { return ap[0]; }
  std::optional<double> ap_mean() const;  // over the ten thresholds
};

struct GroupResult {
  std::string name;  // "seen", "unseen" or "all"
  int num_views = 0;
  std::array<ClassResult, kNumPartClasses> classes;  // indexed by PartClass
  // Means over the classes that have ground truth (AP) or pose pairs (errors).
  std::optional<double> ap50;
  std::optional<double> ap;
  std::optional<double> rotation_deg;
  std::optional<double> translation_paper_cm;
  std::optional<double> translation_3d_cm;
};

struct EvaluationResult {
  GroupResult seen;
  GroupResult unseen;
  GroupResult all;
};

// Accumulates one view at a time, so the file front end holds one view's masks in memory.
class Evaluator {
 public:
  // pred == nullptr: the view has no predictions. Errors name pred->origin and the field.
  Status add(const GtView& gt, const ViewPrediction* pred);
  EvaluationResult finish() const;

 private:
  struct ClassRecord {
    ClassCandidates candidates;
    std::vector<std::optional<PartPose>> pred_poses;
    std::vector<PartPose> gt_poses;
  };
  struct ViewRecord {
    bool seen = false;
    Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
    std::array<ClassRecord, kNumPartClasses> classes;
  };
  GroupResult finish_group(const std::string& name, int which) const;

  std::vector<ViewRecord> views_;
};

// Every prediction must name a view of gt; a gt view absent from preds has no predictions.
Result<EvaluationResult> evaluate(std::span<const GtView> gt, std::span<const ViewPrediction> preds);

// The file front end: ground truth read from split folders (metafile, bbox, segmentation).
Result<GtView> read_ground_truth(const std::filesystem::path& split_dir, const std::string& name);
Result<EvaluationResult> evaluate_splits(std::span<const std::filesystem::path> gt_dirs,
                                         std::span<const ViewPrediction> preds);
Result<std::vector<ViewPrediction>> ground_truth_predictions(std::span<const std::filesystem::path> gt_dirs);

}  // namespace dfgap
