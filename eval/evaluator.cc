#include "eval/evaluator.h"

#include <algorithm>
#include <map>
#include <set>
#include <utility>

namespace dfgap {
namespace fs = std::filesystem;
namespace {

std::string origin_of(const ViewPrediction& p) {
  return p.origin.empty() ? "prediction for view '" + p.name + "'" : p.origin;
}

std::optional<double> mean_of(const std::vector<double>& v) {
  if (v.empty()) return std::nullopt;
  double sum = 0;
  for (double x : v) sum += x;
  return sum / static_cast<double>(v.size());
}

ErrorSummary summarise(std::vector<double> v) {
  ErrorSummary s;
  if (v.empty()) return s;
  s.mean = *mean_of(v);
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  s.median = n % 2 == 1 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
  return s;
}

// A part with no visible pixel cannot be segmented from the image, so it is not ground truth here.
std::vector<cv::Mat> visible_masks(const GtView& gt, std::vector<const GtPart*>& parts) {
  std::vector<cv::Mat> masks;
  for (const auto& p : gt.parts) {
    cv::Mat m = gt.instance == p.instance_id;
    if (cv::countNonZero(m) == 0) continue;
    masks.push_back(std::move(m));
    parts.push_back(&p);
  }
  return masks;
}

}  // namespace

std::optional<double> ClassResult::ap_mean() const {
  if (!ap[0]) return std::nullopt;
  double sum = 0;
  for (const auto& a : ap) sum += a.value_or(0.0);
  return sum / kNumIouThresholds;
}

GtView ground_truth_of(const View& view) {
  GtView gt;
  gt.name = view.meta.name;
  gt.category = view.meta.category;
  gt.camera = view.meta.camera;
  gt.instance = view.instance;
  for (const auto& p : view.parts) gt.parts.push_back({p.cls, p.instance_id, p.pose_in(view.meta.camera)});
  return gt;
}

ViewPrediction prediction_from_ground_truth(const GtView& gt) {
  ViewPrediction out;
  out.name = gt.name;
  std::vector<const GtPart*> parts;
  const std::vector<cv::Mat> masks = visible_masks(gt, parts);
  for (size_t i = 0; i < parts.size(); ++i)
    out.parts.push_back({parts[i]->cls, 1.0, rle_encode(masks[i]), parts[i]->pose, nullptr});
  return out;
}

Status Evaluator::add(const GtView& gt, const ViewPrediction* pred) {
  auto category = find_category(gt.category);
  if (!category)
    return Error{"view '" + gt.name + "': category '" + gt.category + "' is not a known object category"};
  const int H = gt.camera.height, W = gt.camera.width;
  if (gt.instance.type() != CV_32SC1 || gt.instance.rows != H || gt.instance.cols != W)
    return Error{"view '" + gt.name + "': the instance map must be CV_32S of the camera's " +
                 std::to_string(W) + "x" + std::to_string(H)};
  ViewRecord rec;
  rec.seen = category->seen;
  rec.K = gt.camera.K;
  std::vector<const GtPart*> gt_parts;
  const std::vector<cv::Mat> gt_masks = visible_masks(gt, gt_parts);
  std::array<std::vector<const cv::Mat*>, kNumPartClasses> masks_of_class;
  for (size_t g = 0; g < gt_parts.size(); ++g) {
    const int c = static_cast<int>(gt_parts[g]->cls);
    masks_of_class[c].push_back(&gt_masks[g]);
    rec.classes[c].gt_poses.push_back(gt_parts[g]->pose);
    ++rec.classes[c].candidates.num_gt;
  }
  if (pred) {
    const std::string origin = origin_of(*pred);
    if (pred->name != gt.name)
      return Error{origin + ".name: '" + pred->name + "' given for view '" + gt.name + "'"};
    for (size_t i = 0; i < pred->parts.size(); ++i) {
      const PredictedPart& part = pred->parts[i];
      const std::string where = origin + ": parts[" + std::to_string(i) + "].mask";
      if (part.mask.height != H || part.mask.width != W)
        return Error{where + ".size: [" + std::to_string(part.mask.height) + ", " +
                     std::to_string(part.mask.width) + "] but view '" + gt.name + "' is [" +
                     std::to_string(H) + ", " + std::to_string(W) + "]"};
      auto mask = rle_decode(part.mask, where);
      if (!mask) return mask.error();
      const int c = static_cast<int>(part.cls);
      ClassRecord& cr = rec.classes[c];
      std::vector<double> ious;
      for (const cv::Mat* m : masks_of_class[c]) ious.push_back(mask_iou(*mask, *m));
      cr.candidates.scores.push_back(part.score);
      cr.candidates.iou.push_back(std::move(ious));
      cr.pred_poses.push_back(part.pose);
    }
  }
  views_.push_back(std::move(rec));
  return Status::Ok();
}

GroupResult Evaluator::finish_group(const std::string& name, int which) const {
  GroupResult g;
  g.name = name;
  std::vector<const ViewRecord*> members;
  for (const auto& v : views_)
    if (which == 2 || v.seen == (which == 0)) members.push_back(&v);
  g.num_views = static_cast<int>(members.size());
  std::vector<double> ap50s, aps, rots, trans_paper, trans_3d;
  for (int c = 0; c < kNumPartClasses; ++c) {
    std::vector<ClassCandidates> cands;
    for (const ViewRecord* v : members) cands.push_back(v->classes[c].candidates);
    ClassResult& cr = g.classes[c];
    for (int k = 0; k < kNumIouThresholds; ++k) {
      const ClassAp a = class_average_precision(cands, iou_threshold(k));
      cr.ap[k] = a.ap;
      cr.tp[k] = a.tp;
      cr.fp[k] = a.fp;
      cr.num_gt = a.num_gt;
      cr.num_pred = a.tp + a.fp;
      if (k == 0 || k == 5) cr.curves.push_back({iou_threshold(k), a.recall, a.precision});
      if (k != 0) continue;
      std::vector<double> r, tp3, tpp;
      for (size_t v = 0; v < members.size(); ++v) {
        const ClassRecord& rec = members[v]->classes[c];
        for (size_t p = 0; p < a.matched_gt[v].size(); ++p) {
          const int gi = a.matched_gt[v][p];
          if (gi < 0 || !rec.pred_poses[p]) continue;
          const PartPose& pp = *rec.pred_poses[p];
          const PartPose& gp = rec.gt_poses[gi];
          r.push_back(rotation_error_deg(pp.R, gp.R, static_cast<PartClass>(c)));
          tpp.push_back(translation_error_paper_cm(pp.t, gp.t, members[v]->K));
          tp3.push_back(translation_error_3d_cm(pp.t, gp.t));
        }
      }
      cr.pose.pairs = static_cast<int>(r.size());
      cr.pose.rotation_deg = summarise(r);
      cr.pose.translation_paper_cm = summarise(tpp);
      cr.pose.translation_3d_cm = summarise(tp3);
    }
    if (cr.ap50()) {
      ap50s.push_back(*cr.ap50());
      aps.push_back(*cr.ap_mean());
    }
    if (cr.pose.pairs > 0) {
      rots.push_back(cr.pose.rotation_deg.mean);
      trans_paper.push_back(cr.pose.translation_paper_cm.mean);
      trans_3d.push_back(cr.pose.translation_3d_cm.mean);
    }
  }
  g.ap50 = mean_of(ap50s);
  g.ap = mean_of(aps);
  g.rotation_deg = mean_of(rots);
  g.translation_paper_cm = mean_of(trans_paper);
  g.translation_3d_cm = mean_of(trans_3d);
  return g;
}

EvaluationResult Evaluator::finish() const {
  return {finish_group("seen", 0), finish_group("unseen", 1), finish_group("all", 2)};
}

namespace {

// Every prediction must belong to a ground-truth view: a typo in a name would otherwise silently
// score as a missed view.
Result<std::map<std::string, const ViewPrediction*>> index_predictions(
    std::span<const ViewPrediction> preds, const std::set<std::string>& gt_names) {
  std::map<std::string, const ViewPrediction*> by_name;
  for (const auto& p : preds) {
    if (!gt_names.contains(p.name))
      return Error{origin_of(p) + ".name: view '" + p.name + "' is not in the ground truth"};
    auto [it, inserted] = by_name.emplace(p.name, &p);
    if (!inserted)
      return Error{origin_of(p) + ".name: view '" + p.name + "' repeats (first at " +
                   origin_of(*it->second) + ")"};
  }
  return by_name;
}

const ViewPrediction* find_prediction(const std::map<std::string, const ViewPrediction*>& by_name,
                                      const std::string& name) {
  auto it = by_name.find(name);
  return it == by_name.end() ? nullptr : it->second;
}

}  // namespace

Result<EvaluationResult> evaluate(std::span<const GtView> gt, std::span<const ViewPrediction> preds) {
  std::set<std::string> names;
  for (const auto& v : gt)
    if (!names.insert(v.name).second) return Error{"ground truth: view '" + v.name + "' appears twice"};
  auto by_name = index_predictions(preds, names);
  if (!by_name) return by_name.error();
  Evaluator e;
  for (const auto& v : gt)
    if (auto s = e.add(v, find_prediction(*by_name, v.name)); !s) return s.error();
  return e.finish();
}

Result<GtView> read_ground_truth(const fs::path& split_dir, const std::string& name) {
  auto view = read_view(split_dir, name, ViewFields{.rgb = false, .depth = false, .segmentation = true});
  if (!view) return view.error();
  if (!find_category(view->meta.category))
    return Error{(split_dir / "metafile" / (name + ".json")).string() + ": category '" +
                 view->meta.category + "' is not a known object category"};
  return ground_truth_of(*view);
}

namespace {

Result<std::vector<std::pair<fs::path, std::string>>> list_all(std::span<const fs::path> gt_dirs) {
  std::vector<std::pair<fs::path, std::string>> all;
  std::map<std::string, fs::path> where;
  for (const auto& dir : gt_dirs) {
    auto names = list_views(dir);
    if (!names) return names.error();
    for (const auto& n : *names) {
      auto [it, inserted] = where.emplace(n, dir);
      if (!inserted)
        return Error{dir.string() + ": view '" + n + "' is also in " + it->second.string() +
                     " (view names must be unique across --gt folders)"};
      all.emplace_back(dir, n);
    }
  }
  return all;
}

}  // namespace

Result<EvaluationResult> evaluate_splits(std::span<const fs::path> gt_dirs,
                                         std::span<const ViewPrediction> preds) {
  auto all = list_all(gt_dirs);
  if (!all) return all.error();
  std::set<std::string> names;
  for (const auto& [dir, n] : *all) names.insert(n);
  auto by_name = index_predictions(preds, names);
  if (!by_name) return by_name.error();
  Evaluator e;
  for (const auto& [dir, n] : *all) {
    auto gt = read_ground_truth(dir, n);
    if (!gt) return gt.error();
    if (auto s = e.add(*gt, find_prediction(*by_name, n)); !s) return s.error();
  }
  return e.finish();
}

Result<std::vector<ViewPrediction>> ground_truth_predictions(std::span<const fs::path> gt_dirs) {
  auto all = list_all(gt_dirs);
  if (!all) return all.error();
  std::vector<ViewPrediction> out;
  for (const auto& [dir, n] : *all) {
    auto gt = read_ground_truth(dir, n);
    if (!gt) return gt.error();
    out.push_back(prediction_from_ground_truth(*gt));
  }
  return out;
}

}  // namespace dfgap
