#include "model/bench/timing.h"

#include <algorithm>
#include <numeric>

namespace dfgap::bench {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const size_t n = v.size();
  std::sort(v.begin(), v.end());
  return n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
}

FrameTiming summarize(std::span<const Stage> stages, const std::vector<std::vector<int64_t>>& ns) {
  FrameTiming out;
  for (const Stage& s : stages) {
    std::vector<double> ms;
    for (const std::vector<int64_t>& it : ns) {
      int64_t sum = 0;
      for (size_t step : s.steps) sum += it[step];
      ms.push_back(static_cast<double>(sum) / 1e6);
    }
    out.stages.push_back(StageTiming{s.name, s.steps.size(), median(std::move(ms))});
  }
  std::vector<double> whole;
  for (const std::vector<int64_t>& it : ns)
    whole.push_back(static_cast<double>(std::accumulate(it.begin(), it.end(), int64_t{0})) / 1e6);
  out.whole_ms = median(std::move(whole));
  return out;
}

}  // namespace dfgap::bench
