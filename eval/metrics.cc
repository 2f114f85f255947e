#include "eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

namespace dfgap {

double mask_iou(const cv::Mat& a, const cv::Mat& b) {
  CV_Assert(a.type() == CV_8UC1 && b.type() == CV_8UC1 && a.size() == b.size());
  int64_t inter = 0, uni = 0;
  for (int y = 0; y < a.rows; ++y) {
    const uint8_t* pa = a.ptr<uint8_t>(y);
    const uint8_t* pb = b.ptr<uint8_t>(y);
    for (int x = 0; x < a.cols; ++x) {
      const bool ia = pa[x] != 0, ib = pb[x] != 0;
      inter += ia && ib;
      uni += ia || ib;
    }
  }
  return uni == 0 ? 0.0 : static_cast<double>(inter) / static_cast<double>(uni);
}

double voc_average_precision(std::span<const double> recall, std::span<const double> precision) {
  // Sentinels at recall 0 and 1 so the envelope covers the whole recall axis.
  std::vector<double> r{0.0}, p{0.0};
  r.insert(r.end(), recall.begin(), recall.end());
  p.insert(p.end(), precision.begin(), precision.end());
  r.push_back(1.0);
  p.push_back(0.0);
  for (size_t i = p.size() - 1; i > 0; --i) p[i - 1] = std::max(p[i - 1], p[i]);
  double ap = 0;
  for (size_t i = 1; i < r.size(); ++i)
    if (r[i] != r[i - 1]) ap += (r[i] - r[i - 1]) * p[i];
  return ap;
}

ClassAp class_average_precision(std::span<const ClassCandidates> views, double iou_threshold) {
  ClassAp out;
  struct Ranked {
    double score;
    int view;
    int pred;
  };
  std::vector<Ranked> ranked;
  out.matched_gt.resize(views.size());
  for (size_t v = 0; v < views.size(); ++v) {
    out.num_gt += views[v].num_gt;
    out.matched_gt[v].assign(views[v].scores.size(), -1);
    for (size_t p = 0; p < views[v].scores.size(); ++p)
      ranked.push_back({views[v].scores[p], static_cast<int>(v), static_cast<int>(p)});
  }
  // Stable, so equal scores keep view order then part order and results are reproducible.
  std::stable_sort(ranked.begin(), ranked.end(),
                   [](const Ranked& a, const Ranked& b) { return a.score > b.score; });
  std::vector<std::vector<bool>> gt_taken(views.size());
  for (size_t v = 0; v < views.size(); ++v) gt_taken[v].assign(views[v].num_gt, false);
  for (const Ranked& r : ranked) {
    const auto& ious = views[r.view].iou[r.pred];
    int best = -1;
    double best_iou = -1;
    for (int g = 0; g < views[r.view].num_gt; ++g)
      if (!gt_taken[r.view][g] && ious[g] > best_iou) {
        best = g;
        best_iou = ious[g];
      }
    if (best >= 0 && best_iou >= iou_threshold) {
      gt_taken[r.view][best] = true;
      out.matched_gt[r.view][r.pred] = best;
      ++out.tp;
    } else {
      ++out.fp;
    }
    const double n = out.tp + out.fp;
    out.precision.push_back(out.tp / n);
    out.recall.push_back(out.num_gt > 0 ? out.tp / static_cast<double>(out.num_gt) : 0.0);
  }
  if (out.num_gt > 0) out.ap = voc_average_precision(out.recall, out.precision);
  return out;
}

double iou_threshold(int k) { return (50 + 5 * k) / 100.0; }

// The geodesic angle arccos((tr(M) - 1) / 2) of M = R_pred^T R_gt S, evaluated as
// atan2(|vee(M - M^T)| / 2, (tr(M) - 1) / 2): the same angle for a rotation, but arccos alone
// loses half the digits near 0 and 180 deg (identical poses would score ~1e-6 deg, not 0).
double rotation_error_deg(const Eigen::Matrix3d& R_pred, const Eigen::Matrix3d& R_gt, PartClass cls) {
  double best = std::numbers::pi;
  const Eigen::Matrix3d D = R_pred.transpose() * R_gt;
  for (const auto& S : symmetry_set(symmetry_of(cls))) {
    const Eigen::Matrix3d M = D * S;
    const double c = std::clamp((M.trace() - 1.0) / 2.0, -1.0, 1.0);
    const double s = 0.5 * Eigen::Vector3d(M(2, 1) - M(1, 2), M(0, 2) - M(2, 0), M(1, 0) - M(0, 1)).norm();
    best = std::min(best, std::atan2(s, c));
  }
  return best * 180.0 / std::numbers::pi;
}

double translation_error_3d_cm(const Eigen::Vector3d& t_pred, const Eigen::Vector3d& t_gt) {
  return (t_pred - t_gt).norm() * 100.0;
}

double translation_error_paper_cm(const Eigen::Vector3d& t_pred, const Eigen::Vector3d& t_gt,
                                  const Eigen::Matrix3d& K) {
  if (!(t_pred.z() > 0) || !(t_gt.z() > 0)) return translation_error_3d_cm(t_pred, t_gt);
  const double fx = K(0, 0), fy = K(1, 1);
  const double du = fx * (t_pred.x() / t_pred.z() - t_gt.x() / t_gt.z());
  const double dv = fy * (t_pred.y() / t_pred.z() - t_gt.y() / t_gt.z());
  return t_gt.z() * std::hypot(du / fx, dv / fy) * 100.0;
}

}  // namespace dfgap
