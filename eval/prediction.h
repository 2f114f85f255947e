#pragma once
// Predictions as a method hands them to the evaluator: JSON Lines, one view per line (or one
// {"views": [...]} document). docs/evaluation.md is the format's reference.
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/result.h"
#include "dataset/gapart.h"
#include "dataset/view.h"
#include "eval/rle.h"

namespace dfgap {

struct PredictedPart {
  PartClass cls = PartClass::kLineFixedHandle;
  double score = 0;
  Rle mask;
  std::optional<PartPose> pose;  // camera frame; absent = no pose metrics for this part
  nlohmann::json uncertainty;    // null when absent; otherwise kept and written back as is
};

struct ViewPrediction {
  std::string name;
  std::vector<PredictedPart> parts;
  // Where it came from ("preds.jsonl:12", "preds.json:views[3]"), for later error messages.
  std::string origin;
};

// `source` names the text in messages (normally its path).
Result<std::vector<ViewPrediction>> parse_predictions(std::string_view text, const std::string& source);
Result<std::vector<ViewPrediction>> read_predictions(const std::filesystem::path& path);

nlohmann::json prediction_to_json(const ViewPrediction& view);
// JSON Lines, one view per line; written to path.tmp and renamed into place.
Status write_predictions(const std::filesystem::path& path, std::span<const ViewPrediction> views);

}  // namespace dfgap
