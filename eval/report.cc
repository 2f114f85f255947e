#include "eval/report.h"

#include <cstdio>
#include <sstream>
#include <string_view>

namespace dfgap {
namespace {

using Json = nlohmann::json;

std::optional<double> percent(std::optional<double> fraction) {
  if (!fraction) return std::nullopt;
  return *fraction * 100.0;
}

Json or_null(std::optional<double> v) { return v ? Json(*v) : Json(nullptr); }

// Appends piecewise: GCC 12 warns falsely (-Wrestrict) on chained std::string operator+ at -O3.
void add_cell(std::string& row, std::string_view text) { row.append(" ").append(text).append(" |"); }

std::string header_row(std::string_view first, std::initializer_list<std::string_view> extra) {
  std::string h = "|", rule = "|---|";
  add_cell(h, first);
  for (PartClass c : paper_class_order()) {
    add_cell(h, part_class_short(c));
    rule.append("---:|");
  }
  for (std::string_view e : extra) {
    add_cell(h, e);
    rule.append("---:|");
  }
  return h.append("\n").append(rule).append("\n");
}

std::optional<double> error_cell(const ClassResult& c, const ErrorSummary PoseErrors::*which) {
  if (c.pose.pairs == 0) return std::nullopt;
  return (c.pose.*which).mean;
}

Json summary_json(const PoseErrors& p, const ErrorSummary& s) {
  if (p.pairs == 0) return nullptr;
  return {{"mean", s.mean}, {"median", s.median}};
}

Json class_json(const ClassResult& c, PartClass cls) {
  Json per = Json::array(), tp = Json::array(), fp = Json::array(), curves = Json::array();
  for (int k = 0; k < kNumIouThresholds; ++k) {
    per.push_back(or_null(percent(c.ap[k])));
    tp.push_back(c.tp[k]);
    fp.push_back(c.fp[k]);
  }
  for (const auto& curve : c.curves)
    curves.push_back({{"iou_threshold", curve.iou_threshold}, {"recall", curve.recall}, {"precision", curve.precision}});
  return {{"short", std::string(part_class_short(cls))},
          {"num_gt", c.num_gt},
          {"num_pred", c.num_pred},
          {"ap50", or_null(percent(c.ap50()))},
          {"ap", or_null(percent(c.ap_mean()))},
          {"ap_per_threshold", per},
          {"tp", tp},
          {"fp", fp},
          {"pose",
           {{"pairs", c.pose.pairs},
            {"rotation_deg", summary_json(c.pose, c.pose.rotation_deg)},
            {"translation_paper_cm", summary_json(c.pose, c.pose.translation_paper_cm)},
            {"translation_3d_cm", summary_json(c.pose, c.pose.translation_3d_cm)}}},
          {"pr_curves", curves}};
}

Json group_json(const GroupResult& g) {
  Json classes = Json::object();
  for (int c = 0; c < kNumPartClasses; ++c) {
    const auto cls = static_cast<PartClass>(c);
    classes[std::string(part_class_name(cls))] = class_json(g.classes[c], cls);
  }
  return {{"views", g.num_views},
          {"ap50", or_null(percent(g.ap50))},
          {"ap", or_null(percent(g.ap))},
          {"rotation_deg", or_null(g.rotation_deg)},
          {"translation_paper_cm", or_null(g.translation_paper_cm)},
          {"translation_3d_cm", or_null(g.translation_3d_cm)},
          {"classes", classes}};
}

}  // namespace

std::string format_cell(std::optional<double> value) {
  if (!value) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", *value);
  return buf;
}

std::string table1_markdown(const EvaluationResult& r) {
  std::string out = header_row("Split", {"Avg.AP", "Avg.AP50"});
  for (const GroupResult* g : {&r.seen, &r.unseen}) {
    std::string row = "|";
    add_cell(row, g == &r.seen ? "Seen" : "Unseen");
    for (PartClass c : paper_class_order()) add_cell(row, format_cell(percent(g->classes[static_cast<int>(c)].ap50())));
    add_cell(row, format_cell(percent(g->ap)));
    add_cell(row, format_cell(percent(g->ap50)));
    out.append(row).append("\n");
  }
  return out;
}

std::string table2_markdown(const EvaluationResult& r) {
  struct Row {
    const char* label;
    const ErrorSummary PoseErrors::*field;
    std::optional<double> GroupResult::*avg;
  };
  const Row rows[] = {
      {"Rotation (deg)", &PoseErrors::rotation_deg, &GroupResult::rotation_deg},
      {"Translation (cm)", &PoseErrors::translation_paper_cm, &GroupResult::translation_paper_cm},
      {"Translation 3D (cm)", &PoseErrors::translation_3d_cm, &GroupResult::translation_3d_cm},
  };
  std::string out = header_row("Metric", {"Avg"});
  for (const GroupResult* g : {&r.seen, &r.unseen})
    for (const Row& row : rows) {
      std::string line = "|";
      add_cell(line, std::string(g == &r.seen ? "Seen " : "Unseen ").append(row.label));
      for (PartClass c : paper_class_order())
        add_cell(line, format_cell(error_cell(g->classes[static_cast<int>(c)], row.field)));
      add_cell(line, format_cell(g->*row.avg));
      out.append(line).append("\n");
    }
  return out;
}

std::string markdown_report(const EvaluationResult& r) {
  std::ostringstream s;
  s << "## Part segmentation, mask AP50 (%)\n\n"
    << "Views: " << r.seen.num_views << " seen, " << r.unseen.num_views << " unseen. "
    << "Avg.AP is the mean over IoU 0.50:0.05:0.95; \"-\" marks a class with no ground truth.\n\n"
    << table1_markdown(r) << "\n"
    << "## Part pose errors (true positives at IoU 0.50)\n\n"
    << "Translation (cm) is the paper's image-plane error lifted with the ground-truth depth; "
       "Translation 3D (cm) is the full Euclidean error.\n\n"
    << table2_markdown(r);
  return s.str();
}

nlohmann::json result_json(const EvaluationResult& r) {
  Json thresholds = Json::array();
  for (int k = 0; k < kNumIouThresholds; ++k) thresholds.push_back(iou_threshold(k));
  return {{"iou_thresholds", thresholds},
          {"units", {{"ap", "percent"}, {"rotation", "degrees"}, {"translation", "centimetres"}}},
          {"groups", {{"seen", group_json(r.seen)}, {"unseen", group_json(r.unseen)}, {"all", group_json(r.all)}}}};
}

}  // namespace dfgap
