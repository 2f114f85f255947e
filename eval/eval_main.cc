// dfgap-eval: scores a predictions file against one or more ground-truth split folders and
// prints the paper's Table 1 and Table 2; or writes the ground truth out as predictions.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/atomic_file.h"

#include "common/json_fields.h"
#include "eval/evaluator.h"
#include "eval/pr_curve.h"
#include "eval/prediction.h"
#include "eval/report.h"

namespace {

constexpr int kBadInput = 2;
constexpr int kOutputFailed = 1;

int fail(int code, const std::string& message) {
  std::cerr << "dfgap-eval: " << message << "\n";
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Score GAPart segmentation and part poses against ground-truth split folders "
               "(docs/evaluation.md)."};
  std::vector<std::string> gt_args;
  std::string predictions, json_out, markdown_out, pr_dir, write_gt;
  app.add_option("--gt", gt_args, "A ground-truth split folder; repeat for several")->required();
  auto* pred = app.add_option("--predictions", predictions, "Predictions, JSON Lines (or {\"views\": [...]})");
  auto* wgt = app.add_option("--write-ground-truth", write_gt,
                             "Write the ground truth as predictions (score 1, GT pose) to this .jsonl");
  pred->excludes(wgt);
  app.add_option("--json", json_out, "Write every result as JSON here")->needs(pred);
  app.add_option("--markdown", markdown_out, "Write both tables as Markdown here")->needs(pred);
  app.add_option("--pr-curves", pr_dir, "Write a PR-curve PNG per group and class to this folder")->needs(pred);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : kBadInput;
  }
  if (predictions.empty() && write_gt.empty())
    return fail(kBadInput, "give --predictions FILE or --write-ground-truth OUT.jsonl");
  const std::vector<std::filesystem::path> gt_dirs(gt_args.begin(), gt_args.end());

  if (!write_gt.empty()) {
    auto views = dfgap::ground_truth_predictions(gt_dirs);
    if (!views) return fail(kBadInput, views.error().message);
    if (auto s = dfgap::write_predictions(write_gt, *views); !s) return fail(kOutputFailed, s.error().message);
    std::cout << "wrote " << views->size() << " views to " << write_gt << "\n";
    return 0;
  }

  auto preds = dfgap::read_predictions(predictions);
  if (!preds) return fail(kBadInput, preds.error().message);
  auto result = dfgap::evaluate_splits(gt_dirs, *preds);
  if (!result) return fail(kBadInput, result.error().message);
  const std::string report = dfgap::markdown_report(*result);
  std::cout << report;
  if (!json_out.empty())
    if (auto s = dfgap::json::write_file(json_out, dfgap::result_json(*result), 2); !s)
      return fail(kOutputFailed, s.error().message);
  if (!markdown_out.empty())
    if (auto s = dfgap::write_file_atomically(markdown_out, report); !s) return fail(kOutputFailed, s.error().message);
  if (!pr_dir.empty())
    if (auto s = dfgap::write_pr_curves(*result, pr_dir); !s) return fail(kOutputFailed, s.error().message);
  return 0;
}
