#include "app/edge/scoring.h"

#include <cstdio>
#include <optional>

#include "eval/evaluator.h"

namespace dfgap::edge {
namespace {
std::string fmt_opt(const std::optional<double>& v, double scale, const char* unit) {
  if (!v) return "-";
  char b[64];
  std::snprintf(b, sizeof b, "%.2f%s", *v * scale, unit);
  return b;
}
}  // namespace

Result<std::string> score_predictions(const std::filesystem::path& predictions,
                                      const std::vector<std::filesystem::path>& gt) {
  auto preds = read_predictions(predictions);
  if (!preds) return preds.error();
  auto ev = evaluate_splits(gt, *preds);
  if (!ev) return ev.error();
  return "AP50 " + fmt_opt(ev->all.ap50, 100, "") + " (seen " + fmt_opt(ev->seen.ap50, 100, "") + ", unseen " +
         fmt_opt(ev->unseen.ap50, 100, "") + "), rotation error " + fmt_opt(ev->all.rotation_deg, 1, " deg") +
         ", translation error " + fmt_opt(ev->all.translation_3d_cm, 1, " cm");
}

}  // namespace dfgap::edge
