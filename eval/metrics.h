#pragma once
// The benchmark's metrics as pure functions on in-memory data: mask IoU, per-class mask AP with
// greedy matching, and the symmetry-aware pose errors. docs/evaluation.md defines each one.
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Dense>
#include <opencv2/core.hpp>

#include "dataset/gapart.h"

namespace dfgap {

// a, b: CV_8U of one size, nonzero = inside. 0 when both are empty.
double mask_iou(const cv::Mat& a, const cv::Mat& b);

// One view's predictions and ground truth of one class, reduced to what matching needs.
struct ClassCandidates {
  std::vector<double> scores;            // the view's predictions of the class, in part order
  std::vector<std::vector<double>> iou;  // iou[p][g]: prediction p against ground-truth part g
  int num_gt = 0;
};

struct ClassAp {
  std::optional<double> ap;  // a fraction; nullopt when the class has no ground truth
  int tp = 0;
  int fp = 0;
  int num_gt = 0;
  // One point per prediction, in ranked order (score descending, ties in input order).
  std::vector<double> recall;
  std::vector<double> precision;
  // matched_gt[view][p]: the ground-truth index prediction p was matched to, or -1 (FP).
  std::vector<std::vector<int>> matched_gt;
};

ClassAp class_average_precision(std::span<const ClassCandidates> views, double iou_threshold);
// VOC all-point interpolation; recall and precision in ranked order.
double voc_average_precision(std::span<const double> recall, std::span<const double> precision);

// The ten COCO thresholds 0.50, 0.55, ..., 0.95; k in 0-9.
inline constexpr int kNumIouThresholds = 10;
double iou_threshold(int k);

// Degrees; the minimum geodesic angle over the class's symmetry set.
double rotation_error_deg(const Eigen::Matrix3d& R_pred, const Eigen::Matrix3d& R_gt, PartClass cls);
// Centimetres.
double translation_error_3d_cm(const Eigen::Vector3d& t_pred, const Eigen::Vector3d& t_gt);
// Centimetres: the image-plane offset of the projected centres, lifted to metric at the
// ground-truth depth (how the paper scores RGB-only methods). A predicted centre at or behind the
// camera plane cannot be projected; the 3D error stands in for it.
double translation_error_paper_cm(const Eigen::Vector3d& t_pred, const Eigen::Vector3d& t_gt,
                                  const Eigen::Matrix3d& K);

}  // namespace dfgap
