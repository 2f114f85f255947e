#pragma once
// Medians over iterations: on the project's shared, noisy machines a mean follows the worst
// interruptions, the median the typical frame.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "model/bench/stages.h"

namespace dfgap::bench {

double median(std::vector<double> values);  // 0 when empty

struct StageTiming {
  std::string name;
  size_t steps = 0;
  double median_ms = 0;  // of the stage's per-iteration sum of step times
};

struct FrameTiming {
  std::vector<StageTiming> stages;
  double whole_ms = 0;  // of each iteration's sum over every step
};

// ns_per_iteration[i][s]: step s's time in iteration i (Graph::run_profiled's figures).
FrameTiming summarize(std::span<const Stage> stages, const std::vector<std::vector<int64_t>>& ns_per_iteration);

}  // namespace dfgap::bench
