// dfgap-synth: makes the synthetic GAPart benchmark (docs/dataset.md) and measures how fast.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <thread>

#include <CLI/CLI.hpp>

#include "common/json_fields.h"
#include "dataset/synth/generator.h"
#include "dataset/synth/sizes.h"

namespace fs = std::filesystem;
using namespace dfgap;
using namespace dfgap::synth;

namespace {

constexpr int kGeneratorVersion = 2;  // 2: camera presets, object_scale, lifting Box lids

// What the command line sets on top of a preset; applied once the preset is known.
struct RenderOptions {
  std::string camera = "gapartnet";
  int size = 0;  // image width; 0: the preset's native size
  int min_part_pixels = 10;
};

void add_render_options(CLI::App* app, RenderOptions& o) {
  app->add_option("--camera", o.camera,
                  "Camera preset: gapartnet (GAPartNet's 3.5-5.5 m sphere, normalised objects, 320x320) or "
                  "gripper (wrist camera 0.3-1.5 m in front of life-size objects, 65 deg, 640x480)")
      ->capture_default_str()->check(CLI::IsMember(std::vector<std::string>(preset_names().begin(), preset_names().end())));
  app->add_option("--size", o.size, "Image width in pixels, the height following the preset's aspect (default: the preset's; 800 for the paper's gapartnet)")
      ->check(CLI::Range(64, 2048));
  app->add_option("--min-part-pixels", o.min_part_pixels, "Parts with fewer visible pixels count as object body")
      ->capture_default_str()->check(CLI::Range(1, 100000));
}

Result<SynthConfig> render_config(const RenderOptions& o) {
  auto cfg = preset_config(o.camera);
  if (!cfg) return cfg.error();
  if (o.size > 0) {
    cfg->height = static_cast<int>(std::lround(static_cast<double>(o.size) * cfg->height / cfg->width));
    cfg->width = o.size;
  }
  cfg->min_part_pixels = o.min_part_pixels;
  return cfg;
}

// Parts per class of one split and their share, for the summary and the manifest.
json::json class_balance(const PartCounts& counts) {
  int64_t total = 0;
  for (const auto& c : counts.per_class) total += c.load();
  json::json j = json::json::object();
  for (int i = 0; i < kNumPartClasses; ++i) j[std::string(part_class_name(static_cast<PartClass>(i)))] = counts.per_class[i].load();
  std::printf("  %-20s %8s %7s\n", "class", "parts", "share");
  for (int i = 0; i < kNumPartClasses; ++i) {
    const int64_t n = counts.per_class[i].load();
    std::printf("  %-20s %8lld %6.1f%%\n", std::string(part_class_name(static_cast<PartClass>(i))).c_str(),
                static_cast<long long>(n), total ? 100.0 * static_cast<double>(n) / static_cast<double>(total) : 0.0);
  }
  return j;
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
  json::json j = {{"generator_version", kGeneratorVersion}, {"seed", seed}, {"camera_preset", preset_name(c.preset)},
                  {"width", c.width}, {"height", c.height}, {"fov_deg", c.fov_deg},
                  {"min_part_pixels", c.min_part_pixels}};
  if (c.preset == CameraPreset::kGripper) {
    j["front_distance_m"] = {c.front_distance_min, c.front_distance_max};
    j["front_cone_deg"] = c.front_cone_deg;
    j["elevation_deg"] = {c.elevation_min_deg, c.elevation_max_deg};
  } else {
    j["polar_deg"] = {c.polar_min_deg, c.polar_max_deg};
    j["azimuth_deg"] = {c.azimuth_min_deg, c.azimuth_max_deg};
    j["radius_m"] = {c.radius_min, c.radius_max};
  }
  if (c.metric_scale)
    j["object_scale"] = "metric";
  else
    j["object_diagonal_m"] = {c.diagonal_min, c.diagonal_max};
  return j;
}

uint64_t directory_bytes(const fs::path& dir) {
  uint64_t total = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) total += e.file_size();
  return total;
}

// The size table of docs/dataset.md: life-size extents per category.
int print_sizes(int objects, uint64_t seed) {
  std::printf("| category | width (m) | depth (m) | height (m) | diagonal (m) |\n|---|---|---|---|---|\n");
  for (const auto& c : measure_sizes(objects, seed)) {
    auto cell = [](const Spread& s) {
      char b[64];
      std::snprintf(b, sizeof b, "%.2f-%.2f (%.2f)", s.min, s.max, s.median);
      return std::string(b);
    };
    std::printf("| %s | %s | %s | %s | %s |\n", c.category.c_str(), cell(c.width).c_str(), cell(c.depth).c_str(),
                cell(c.height).c_str(), cell(c.diagonal).c_str());
  }
  std::printf("min-max (median) over %d objects per category, rest pose\n", objects);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dfgap-synth: the procedural GAPartNet-like benchmark"};
  app.require_subcommand(1);
  RenderOptions render;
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
  add_render_options(gen, render);

  auto* bench = app.add_subcommand("bench", "Time the generation of N views (written to a scratch folder)");
  int bench_views = 10000;
  fs::path bench_dir = fs::temp_directory_path() / "dfgap-synth-bench";
  bool keep = false;
  bench->add_option("--views", bench_views, "Views to generate")->capture_default_str()->check(CLI::Range(1, 1000000));
  bench->add_option("--out", bench_dir, "Scratch folder (removed afterwards unless --keep)")->capture_default_str();
  bench->add_flag("--keep", keep, "Keep the generated views");
  bench->add_option("--threads", threads, "Worker threads")->capture_default_str()->check(CLI::Range(1, 64));
  add_render_options(bench, render);

  auto* sizes = app.add_subcommand("sizes", "Life-size extents of N objects per category (metres)");
  int size_objects = 200;
  sizes->add_option("--objects", size_objects, "Objects per category")->capture_default_str()->check(CLI::Range(1, 100000));

  CLI11_PARSE(app, argc, argv);
  if (*sizes) return print_sizes(size_objects, seed);
  auto parsed = render_config(render);
  if (!parsed) {
    std::cerr << "dfgap-synth: " << parsed.error().message << "\n";
    return 2;
  }
  const SynthConfig cfg = *parsed;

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
      PartCounts counts;
      Status s = generate_split(out / spec.name, cfg, views, threads, terminal_progress(spec.name), nullptr, &counts);
      if (!s) {
        std::cerr << "dfgap-synth: " << s.error().message << "\n";
        return 1;
      }
      json::json cats = json::json::object();
      for (const auto& v : views) cats[v.category] = cats.value(v.category, 0) + 1;
      manifest["splits"][spec.name] = {{"seen_categories", spec.seen}, {"objects", spec.objects}, {"views_per_object", spec.views_per_object},
                                       {"views", views.size()}, {"views_per_category", cats}};
      std::printf("%s: %zu views, annotated parts per class:\n", spec.name.c_str(), views.size());
      manifest["splits"][spec.name]["parts_per_class"] = class_balance(counts);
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
