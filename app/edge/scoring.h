#pragma once
// Replay's predictions scored against ground-truth splits (eval/evaluator.h), as the summary's
// words.
#include <filesystem>
#include <string>
#include <vector>

#include "common/result.h"

namespace dfgap::edge {

// "AP50 12.50 (seen 25.00, unseen 0.00), rotation error 31.20 deg, translation error 4.10 cm"
// ("-" where there is nothing to score).
Result<std::string> score_predictions(const std::filesystem::path& predictions,
                                      const std::vector<std::filesystem::path>& gt);

}  // namespace dfgap::edge
