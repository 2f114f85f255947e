#pragma once
// Evaluation results as the paper shows them (Table 1: mask AP50 per class; Table 2: pose errors
// per class) in Markdown, and as one JSON document with everything. AP is in percent in both.
#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "common/result.h"
#include "eval/evaluator.h"

namespace dfgap {

// Two decimals; "-" for an undefined value.
std::string format_cell(std::optional<double> value);

std::string table1_markdown(const EvaluationResult& r);
std::string table2_markdown(const EvaluationResult& r);
// Both tables under headings, with the view and ground-truth counts.
std::string markdown_report(const EvaluationResult& r);

nlohmann::json result_json(const EvaluationResult& r);

}  // namespace dfgap
