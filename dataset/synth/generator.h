#pragma once
// From a seed to GAPartNet-style views: builds an object of a category, places it (life size or
// GAPartNet's normalised size), samples its joint state, a camera of the preset and the lights,
// renders, and annotates every visible GAPart.
// Each view depends only on its own seeds, so views can be made in any order on any thread.
#include <array>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "common/result.h"
#include "dataset/gapart.h"
#include "dataset/synth/config.h"
#include "dataset/view.h"

namespace dfgap::synth {

struct ViewRequest {
  std::string category;
  int model_id = 0;
  int render_idx = 0;
  uint64_t object_seed = 0;
  uint64_t view_seed = 0;
};

Result<View> render_view(const SynthConfig& config, const ViewRequest& request);

struct SplitSpec {
  std::string name;  // train, val, test-seen, test-unseen
  bool seen = true;  // which categories it draws from
  int objects = 0;
  int views_per_object = 4;
  int model_id_base = 0;
};

// The split's views in order; categories take turns, from a start that depends on the split.
std::vector<ViewRequest> plan_split(const SplitSpec& spec, uint64_t seed);

struct Progress {
  std::function<void(int done, int total)> report;  // called from worker threads
};

// Seconds spent in each stage, summed over workers (for the benchmark's breakdown).
struct StageTimes {
  std::atomic<int64_t> render_us{0};
  std::atomic<int64_t> write_us{0};
};

// Annotated parts per class over the views written: the benchmark's class balance.
struct PartCounts {
  std::array<std::atomic<int64_t>, kNumPartClasses> per_class{};
};

// Renders and writes the split's views with `threads` workers, then its index.txt.
Status generate_split(const std::filesystem::path& split_dir, const SynthConfig& config,
                      const std::vector<ViewRequest>& views, int threads, const Progress& progress = {},
                      StageTimes* times = nullptr, PartCounts* counts = nullptr);

// The default benchmark: train / val / test-seen / test-unseen (GAPartNet's split by category).
std::vector<SplitSpec> default_splits(int train_objects, int eval_objects, int views_per_object);

}  // namespace dfgap::synth
