#include "dataset/synth/sizes.h"

#include <algorithm>

#include "dataset/synth/categories.h"

namespace dfgap::synth {
namespace {

Spread spread(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return {v.front(), v[v.size() / 2], v.back()};
}

}  // namespace

std::vector<CategorySizes> measure_sizes(int n, uint64_t seed) {
  std::vector<CategorySizes> out;
  for (const auto& category : buildable_categories()) {
    std::vector<double> w, d, h, diag;
    for (int i = 0; i < n; ++i) {
      Rng rng(hash_combine(seed, static_cast<uint64_t>(i)));
      auto o = build_object(category, rng);
      if (!o) continue;  // every listed category builds (categories' own test)
      const Eigen::Vector3d e = o->rest_box().sizes();
      d.push_back(e.x());
      w.push_back(e.y());
      h.push_back(e.z());
      diag.push_back(e.norm());
    }
    if (diag.empty()) continue;
    out.push_back({std::string(category), spread(w), spread(d), spread(h), spread(diag)});
  }
  return out;
}

}  // namespace dfgap::synth
