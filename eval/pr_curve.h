#pragma once
// Precision-recall plots, one PNG per group and part class, drawn with OpenCV alone so the
// evaluator needs no plotting stack.
#include <filesystem>
#include <span>
#include <string>

#include <opencv2/core.hpp>

#include "common/result.h"
#include "eval/evaluator.h"

namespace dfgap {

// A BGR image; each curve is drawn as its interpolated precision envelope, the area under which
// is the AP.
cv::Mat draw_pr_curve(const std::string& title, std::span<const PrCurve> curves);
// DIR/<group>_<class>.png for every group with views and every class with ground truth.
Status write_pr_curves(const EvaluationResult& r, const std::filesystem::path& dir);

}  // namespace dfgap
