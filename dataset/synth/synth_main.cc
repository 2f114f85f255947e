// dfgap-synth: makes the synthetic GAPart benchmark (docs/dataset.md) and measures how fast.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <thread>

#include <CLI/CLI.hpp>

#include "common/json_fields.h"
#include "dataset/synth/generator.h"

namespace fs = std::filesystem;
using namespace dfgap;
using namespace dfgap::synth;

namespace {

constexpr int kGeneratorVersion = 1;

void add_render_options(CLI::App* app, SynthConfig& cfg) {
  app->add_option("--size", cfg.width, "Image width and height in pixels (320 edge, 800 paper)")
      ->check(CLI::Range(64, 2048));
  app->add_option("--min-part-pixels", cfg.min_part_pixels, "Parts with fewer visible pixels count as object body")
      ->check(CLI::Range(1, 100000));
}

Progress terminal_progress(const std::string& label) {
  auto start = std::chrono::steady_clock::now();
  return {[label, start](int done, int total) {
    if (done % 50 != 0 && done != total) return;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::fprintf(stderr, "\r%-12s %6d/%d views  %6.1f views/s", label.c_str(), done, total, done / std::max(s, 1e-9));
    if (done == total) std::fprintf(stderr, "\n");
  }};
}

json::json config_json(const SynthConfig& c, uint64_t seed) {
  return {{"generator_version", kGeneratorVersion}, {"seed", seed}, {"width", c.width}, {"height", c.height},
          {"fov_deg", c.fov_deg}, {"polar_deg", {c.polar_min_deg, c.polar_max_deg}},
          {"azimuth_deg", {c.azimuth_min_deg, c.azimuth_max_deg}}, {"radius_m", {c.radius_min, c.radius_max}},
          {"object_diagonal_m", {c.diagonal_min, c.diagonal_max}}, {"min_part_pixels", c.min_part_pixels}};
}

uint64_t directory_bytes(const fs::path& dir) {
  uint64_t total = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) total += e.file_size();
  return total;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dfgap-synth: the procedural GAPartNet-like benchmark"};
  app.require_subcommand(1);
  SynthConfig cfg;
  uint64_t seed = 1;
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));

  auto* gen = app.add_subcommand("generate", "Generate the train / val / test-seen / test-unseen splits");
  fs::path out = "data/gapart-synth";
  int train_objects = 1500, eval_objects = 125, views_per_object = 4;
  std::vector<std::string> only;
  gen->add_option("--out", out, "Output directory")->capture_default_str();
  gen->add_option("--seed", seed, "Seed; the same seed gives the same files")->capture_default_str();
  gen->add_option("--train-objects", train_objects, "Objects in train")->capture_default_str()->check(CLI::NonNegativeNumber);
  gen->add_option("--eval-objects", eval_objects, "Objects in each of val, test-seen, test-unseen")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  gen->add_option("--views-per-object", views_per_object, "Views of each object")->capture_default_str()->check(CLI::Range(1, 100));
  gen->add_option("--splits", only, "Only these splits (default: all four)")->delimiter(',');
  gen->add_option("--threads", threads, "Worker threads")->capture_default_str()->check(CLI::Range(1, 64));
  add_render_options(gen, cfg);

  auto* bench = app.add_subcommand("bench", "Time the generation of N views (written to a scratch folder)");
  int bench_views = 10000;
  fs::path bench_dir = fs::temp_directory_path() / "dfgap-synth-bench";
  bool keep = false;
  bench->add_option("--views", bench_views, "Views to generate")->capture_default_str()->check(CLI::Range(1, 1000000));
  bench->add_option("--out", bench_dir, "Scratch folder (removed afterwards unless --keep)")->capture_default_str();
  bench->add_flag("--keep", keep, "Keep the generated views");
  bench->add_option("--threads", threads, "Worker threads")->capture_default_str()->check(CLI::Range(1, 64));
  add_render_options(bench, cfg);

  CLI11_PARSE(app, argc, argv);
  cfg.height = cfg.width;

  if (*gen) {
    std::error_code ec;
    fs::create_directories(out, ec);
    if (ec) {
      std::cerr << "dfgap-synth: " << out << ": " << ec.message() << "\n";
      return 2;
    }
    json::json manifest = config_json(cfg, seed);
    manifest["splits"] = json::json::object();
    for (const auto& spec : default_splits(train_objects, eval_objects, views_per_object)) {
      if (!only.empty() && std::find(only.begin(), only.end(), spec.name) == only.end()) continue;
      const auto views = plan_split(spec, seed);
      Status s = generate_split(out / spec.name, cfg, views, threads, terminal_progress(spec.name));
      if (!s) {
        std::cerr << "dfgap-synth: " << s.error().message << "\n";
        return 1;
      }
      json::json cats = json::json::object();
      for (const auto& v : views) cats[v.category] = cats.value(v.category, 0) + 1;
      manifest["splits"][spec.name] = {{"seen_categories", spec.seen}, {"objects", spec.objects}, {"views_per_object", spec.views_per_object},
                                       {"views", views.size()}, {"views_per_category", cats}};
    }
    if (auto s = json::write_file(out / "manifest.json", manifest, 2); !s) {
      std::cerr << "dfgap-synth: " << s.error().message << "\n";
      return 1;
    }
    std::cout << "wrote " << out.string() << "\n";
    return 0;
  }

  // bench
  SplitSpec spec{"bench", true, (bench_views + 3) / 4, 4, 0};
  auto views = plan_split(spec, seed);
  views.resize(static_cast<size_t>(bench_views));
  std::error_code ec;
  fs::remove_all(bench_dir, ec);
  const auto t0 = std::chrono::steady_clock::now();
  StageTimes times;
  Status s = generate_split(bench_dir, cfg, views, threads, terminal_progress("bench"), &times);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!s) {
    std::cerr << "dfgap-synth: " << s.error().message << "\n";
    return 1;
  }
  const uint64_t bytes = directory_bytes(bench_dir);
  std::printf("%d views at %dx%d with %d threads: %.1f s (%.1f views/s, %.1f ms per view per thread), %.1f KiB per view\n",
              bench_views, cfg.width, cfg.height, threads, secs, bench_views / secs, 1000.0 * secs * threads / bench_views,
              static_cast<double>(bytes) / 1024.0 / bench_views);
  std::printf("per view and thread: render %.1f ms, encode + write %.1f ms\n",
              static_cast<double>(times.render_us.load()) / 1000.0 / bench_views,
              static_cast<double>(times.write_us.load()) / 1000.0 / bench_views);
  if (!keep) fs::remove_all(bench_dir, ec);
  return 0;
}
