#pragma once
// From a seed to GAPartNet-style views: builds an object of a category, samples its joint state,
// a camera on GAPartNet's sphere and the lights, renders, and annotates every visible GAPart.
// Each view depends only on its own seeds, so views can be made in any order on any thread.
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "common/result.h"
#include "dataset/view.h"

namespace dfgap::synth {

struct SynthConfig {
  int width = 320;
  int height = 320;
  double fov_deg = 35.0;  // GAPartNet's camera; fx = (width / 2) / tan(fov / 2)
  double polar_min_deg = 30, polar_max_deg = 80;
  double azimuth_min_deg = 120, azimuth_max_deg = 240;
  double radius_min = 3.5, radius_max = 5.5;
  double diagonal_min = 1.5, diagonal_max = 2.2;  // object size after normalisation (metres)
  int min_part_pixels = 10;  // smaller visible parts are labelled object body
  double noise_max = 3.0;    // sensor noise sigma, 8-bit levels
};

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

// Renders and writes the split's views with `threads` workers, then its index.txt.
Status generate_split(const std::filesystem::path& split_dir, const SynthConfig& config,
                      const std::vector<ViewRequest>& views, int threads, const Progress& progress = {},
                      StageTimes* times = nullptr);

// The default benchmark: train / val / test-seen / test-unseen (GAPartNet's split by category).
std::vector<SplitSpec> default_splits(int train_objects, int eval_objects, int views_per_object);

}  // namespace dfgap::synth
