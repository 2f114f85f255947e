// dfgap-bench: the engine's frame time per stage on a model file (the segmentation graph, then the
// pose graph on one part), with OpenCV DNN 4.6 in the same process on the ONNX exports of the
// same spans, as ratios; --json writes the figures for
// report.py, which adds the PyTorch and ONNX Runtime peers (run.sh runs them all). Exit status
// 0, 2 bad input (one line), 1 a run failed.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "model/bench/frame.h"
#include "model/bench/opencv_peer.h"
#include "model/bench/stages.h"
#include "model/bench/timing.h"
#include "model/engine/network/network.h"
#include "model/engine/ops/xnnpack/operator.h"

namespace {

using dfgap::Result;
using dfgap::Status;
using namespace dfgap::bench;

constexpr int kBadInput = 2;
constexpr int kRunFailed = 1;

double ms_of(std::chrono::steady_clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

// A peer graph with the span of ours it is compared with.
struct PeerRun {
  std::string span, file;
  std::optional<OpencvNet> net;
  std::vector<double> ms;
};

std::string with_commas(size_t n) {
  const std::string digits = std::to_string(n);
  std::string s;
  for (size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) s += ',';
    s += digits[i];
  }
  return s;
}

// ours / peer spans (docs/performance.md says which are comparable): the sum of the stages each
// covers; a span the engine's graphs do not have yet is absent.
nlohmann::json our_spans(const FrameTiming& t, std::span<const std::string> step_names) {
  auto stage = [&](const char* name) -> std::optional<double> {
    for (const StageTiming& s : t.stages)
      if (s.name == name) return s.median_ms;
    return std::nullopt;
  };
  bool has_heads = false;
  for (const std::string& n : step_names) has_heads = has_heads || n.starts_with("seg.det.");
  nlohmann::json j = nlohmann::json::object();
  const std::optional<double> b = stage("backbone"), m = stage("MPM"), f = stage("fuse + pyramid"),
                              r = stage("RPN + heads"), vit = stage("pose ViT"), heads = stage("pose heads");
  if (b) j["backbone"] = *b;
  if (b && f) j["features"] = *b + m.value_or(0) + *f;
  // The peers' whole segmentation stage ends at the 28 x 28 mask probabilities: ours without the
  // pasting at the view's size ("part masks").
  if (b && f && r) j[has_heads ? "seg_full" : "proposals"] = *b + m.value_or(0) + *f + *r;
  if (vit) j["pose_vit"] = *vit;
  if (vit && heads) j["pose_full"] = *vit + *heads;
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Time the engine's graph per stage, with OpenCV DNN on the same spans (docs/performance.md)."};
  std::string model, frame_dir, onnx_dir, json_out, label = "edge";
  size_t threads = 1;
  int iterations = 20, warmup = 2;
  size_t slowest = 0;
  int pose_parts = 16;
  int live_parts = 1;
  app.add_option("--model", model, "The model file")->required();
  app.add_option("--frame", frame_dir, "The frame every peer reads (torch_peer.py frame); default: a synthetic ramp");
  app.add_option("--onnx", onnx_dir, "dfgap.onnx_export's output: OpenCV DNN runs seg_backbone_opencv and pose_vit");
  app.add_option("--threads", threads, "Threads for XNNPACK and OpenCV")->check(CLI::Range(1, 64));
  app.add_option("--iterations", iterations, "Timed frames")->check(CLI::Range(1, 100000));
  app.add_option("--warmup", warmup, "Untimed frames first")->check(CLI::Range(0, 1000));
  app.add_option("--label", label, "The config's name in the output (edge, paper)");
  app.add_option("--slowest", slowest, "Also print this many slowest steps");
  app.add_option("--pose-parts", pose_parts, "Parts the pose graph is planned for (one is live)")
      ->check(CLI::Range(1, 64));
  app.add_option("--live-parts", live_parts, "Live parts per frame, each the frame's crop (at most --pose-parts)")
      ->check(CLI::Range(1, 64));
  app.add_option("--json", json_out, "Write the figures here for report.py");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : kBadInput;
  }
  auto fail = [](int code, const std::string& what) {
    std::cerr << "dfgap-bench: error: " << what << "\n";
    return code;
  };

  Result<dfgap::engine::ops::xnn::ThreadPool> pool = dfgap::engine::ops::xnn::ThreadPool::create(threads);
  if (!pool) return fail(kBadInput, pool.error().message);

  BenchFrame frame;
  if (!frame_dir.empty()) {
    Result<BenchFrame> f = read_frame(frame_dir);
    if (!f) return fail(kBadInput, f.error().message);
    frame = std::move(*f);
  }
  namespace network = dfgap::engine::network;
  const auto setup_start = std::chrono::steady_clock::now();
  Result<dfgap::engine::ModelFile> file = dfgap::engine::ModelFile::open(model);
  if (!file) return fail(kBadInput, file.error().message);
  // One weight block read by both graphs, as the application holds it.
  Result<dfgap::engine::WeightBlock> weights = network::load_weights(std::move(*file), true, true);
  if (!weights) return fail(kBadInput, model + ": " + weights.error().message);
  network::SegmentationOptions seg_options;
  seg_options.xnnpack = &*pool;
  // The stride-4 / stride-8 maps stay readable for the comparison with OpenCV.
  seg_options.keep_intermediates = true;
  seg_options.part_masks = dfgap::engine::graph::PartMaskOptions{};
  seg_options.part_masks->view_height = frame.view_height;  // 0 (no frame): the network's size
  seg_options.part_masks->view_width = frame.view_width;
  Result<network::SegmentationGraph> net = network::build_segmentation(*weights, seg_options);
  if (!net) return fail(kBadInput, net.error().message);
  network::PoseOptions pose_options;
  pose_options.xnnpack = &*pool;
  pose_options.max_parts = pose_parts;
  Result<network::PoseGraph> pose = network::build_pose(*weights, pose_options);
  if (!pose) return fail(kBadInput, pose.error().message);
  const double setup_ms = ms_of(std::chrono::steady_clock::now() - setup_start);
  const dfgap::engine::graph::Graph& graph = net->graph;
  const dfgap::engine::graph::Graph& pose_graph = pose->graph;
  const dfgap::engine::Tensor& image = graph.tensor(net->features.image);
  const dfgap::engine::Tensor& crops = pose_graph.tensor(pose->inputs.crops);
  const int64_t size = image.shape[1], crop_size = crops.shape[1];
  if (live_parts > pose_parts) return fail(kBadInput, "--live-parts is more than --pose-parts");

  if (frame_dir.empty()) {
    frame.source = "synthetic ramp";
    frame.image.shape = {1, 3, size, size};
    frame.image.values.resize(static_cast<size_t>(3 * size * size));
    for (size_t i = 0; i < frame.image.values.size(); ++i) frame.image.values[i] = static_cast<float>(i % 251) / 250.0f;
    frame.crop.shape = {1, 3, crop_size, crop_size};
    frame.crop.values.resize(static_cast<size_t>(3 * crop_size * crop_size));
    for (size_t i = 0; i < frame.crop.values.size(); ++i) frame.crop.values[i] = static_cast<float>(i % 97) / 48.0f - 1.0f;
    frame.geometry.shape = {1, 4};
    frame.geometry.values = {0.0f, 0.0f, 0.3f, 0.3f};
  }
  if (!copy_nchw_to_nhwc(frame.image, image))
    return fail(kBadInput, frame_dir + ": image is not [1, 3, " + std::to_string(size) + ", " + std::to_string(size) + "]");
  if (!copy_nchw_to_nhwc(frame.crop, crops))
    return fail(kBadInput, frame_dir + ": crop is not [1, 3, " + std::to_string(crop_size) + ", " +
                               std::to_string(crop_size) + "]");
  // The segmentation graph normalises its input in place, so each frame starts from a copy; the
  // pose graph's inputs are written each frame too: `live_parts` live parts, each the frame's crop.
  const std::vector<float> input(image.as<float>(), image.as<float>() + image.shape.elements());
  const size_t crop_floats = static_cast<size_t>(crops.shape.elements() / crops.shape[0]);
  for (int p = 1; p < live_parts; ++p)
    std::copy(crops.as<float>(), crops.as<float>() + crop_floats, crops.as<float>() + p * crop_floats);
  auto write_inputs = [&] {
    std::copy(input.begin(), input.end(), image.as<float>());
    for (int p = 0; p < live_parts; ++p) {
      std::copy(frame.geometry.values.begin(), frame.geometry.values.end(),
                pose_graph.tensor(pose->inputs.geometry).as<float>() + 4 * p);
      pose_graph.tensor(pose->inputs.classes).as<int32_t>()[p] = frame.part_class;
    }
    *pose_graph.tensor(pose->inputs.count).as<int32_t>() = live_parts;
  };

  cv::setNumThreads(static_cast<int>(threads));
  std::vector<PeerRun> peers;
  if (!onnx_dir.empty()) {
    peers.push_back({"backbone", "seg_backbone_opencv.onnx", std::nullopt, {}});
    peers.push_back({"pose_vit", "pose_vit.onnx", std::nullopt, {}});
    for (PeerRun& p : peers) {
      Result<OpencvNet> n = OpencvNet::load(onnx_dir + "/" + p.file, p.span == "backbone" ? frame.image : frame.crop);
      if (!n) return fail(kBadInput, n.error().message);
      p.net = std::move(*n);
    }
  }

  // Ours and each peer take turns frame by frame, so a burst of load from the machine's other
  // jobs falls on all of them alike.
  // One frame: the segmentation graph, then one part's pose; their steps side by side.
  std::vector<int64_t> ns(graph.steps() + pose_graph.steps());
  const std::span<int64_t> seg_ns(ns.data(), graph.steps()), pose_ns(ns.data() + graph.steps(), pose_graph.steps());
  std::vector<std::string> step_names(graph.step_names().begin(), graph.step_names().end());
  step_names.insert(step_names.end(), pose_graph.step_names().begin(), pose_graph.step_names().end());
  std::vector<std::vector<int64_t>> timed;
  for (int i = 0; i < warmup + iterations; ++i) {
    write_inputs();
    if (Status s = graph.run_profiled(seg_ns); !s) return fail(kRunFailed, s.error().message);
    if (Status s = pose_graph.run_profiled(pose_ns); !s) return fail(kRunFailed, s.error().message);
    if (i >= warmup) timed.push_back(ns);
    for (PeerRun& p : peers) {
      const auto start = std::chrono::steady_clock::now();
      if (Status s = p.net->run(); !s) return fail(kRunFailed, p.file + ": " + s.error().message);
      if (i >= warmup) p.ms.push_back(ms_of(std::chrono::steady_clock::now() - start));
    }
  }

  const std::vector<Stage> stages = group_stages(step_names);
  const FrameTiming t = summarize(stages, timed);
  const nlohmann::json spans = our_spans(t, step_names);
  const size_t weight_bytes = weights->mapped_bytes() + weights->owned_bytes();
  const auto& plan = graph.plan();
  const auto& pose_plan = pose_graph.plan();
  const int32_t detections = *graph.tensor(net->detections.count).as<const int32_t>();
  const int32_t part_masks = *graph.tensor(net->parts->count).as<const int32_t>();

  std::printf("dfgap-bench: %s config, model %s\n", label.c_str(), model.c_str());
  std::printf("frame: %s, image [1, 3, %lld, %lld], %d detections, %d part masks; pose: %d live part%s of %d planned\n",
              frame.source.c_str(), static_cast<long long>(size), static_cast<long long>(size), detections, part_masks,
              live_parts, live_parts == 1 ? "" : "s", pose_parts);
  std::printf("threads: %zu (the engine's XNNPACK operators and OpenCV DNN; the engine's other steps on one)\n", threads);
  std::printf("iterations: %d after %d warm-up, medians; setup %.0f ms\n", iterations, warmup, setup_ms);
  std::printf("arena: %s bytes (lower bound %s bytes live at one step); pose arena: %s bytes; weights: %s bytes\n\n",
              with_commas(plan.arena_bytes).c_str(), with_commas(plan.peak_bytes).c_str(),
              with_commas(pose_plan.arena_bytes).c_str(), with_commas(weight_bytes).c_str());
  std::printf("| stage | steps | median ms | share |\n|---|---:|---:|---:|\n");
  for (const StageTiming& s : t.stages)
    std::printf("| %s | %zu | %.2f | %.0f %% |\n", s.name.c_str(), s.steps, s.median_ms,
                t.whole_ms > 0 ? 100.0 * s.median_ms / t.whole_ms : 0.0);
  std::printf("| whole frame | %zu | %.2f | 100 %% |\n", step_names.size(), t.whole_ms);
  if (slowest > 0) {
    std::vector<std::pair<double, size_t>> by_time;
    for (size_t s = 0; s < step_names.size(); ++s) {
      std::vector<double> ms;
      for (const std::vector<int64_t>& it : timed) ms.push_back(static_cast<double>(it[s]) / 1e6);
      by_time.emplace_back(median(std::move(ms)), s);
    }
    std::sort(by_time.rbegin(), by_time.rend());
    std::printf("\n| slowest step | index | median ms |\n|---|---:|---:|\n");
    for (size_t k = 0; k < std::min(slowest, by_time.size()); ++k)
      std::printf("| %s | %zu | %.2f |\n", step_names[by_time[k].second].c_str(), by_time[k].second,
                  by_time[k].first);
  }
  nlohmann::json opencv = nlohmann::json::object();
  if (!peers.empty()) {
    std::printf("\n| span | OpenCV DNN %s graph | ours ms | OpenCV ms | OpenCV / ours |\n|---|---|---:|---:|---:|\n",
                CV_VERSION);
    for (PeerRun& p : peers) {
      const double theirs = median(p.ms);
      opencv[p.span] = theirs;
      if (spans.contains(p.span))
        std::printf("| %s | %s | %.2f | %.2f | %.2f |\n", p.span.c_str(), p.file.c_str(), spans[p.span].get<double>(),
                    theirs, theirs / spans[p.span].get<double>());
      else
        std::printf("| %s | %s | - | %.2f | - |\n", p.span.c_str(), p.file.c_str(), theirs);
    }
  }
  // The backbone's stride-4 and stride-8 maps against OpenCV's on the same frame.
  nlohmann::json agreement = nlohmann::json::object();
  for (const PeerRun& p : peers) {
    if (p.span != "backbone") continue;
    const std::pair<const char*, dfgap::engine::graph::TensorId> ours[] = {{"stride4", net->features.stride4},
                                                                           {"stride8", net->features.stride8}};
    for (const auto& [name, id] : ours)
      for (const cv::Mat& m : p.net->outputs())
        if (std::optional<double> e = max_relative_error(m, graph.tensor(id))) agreement[name] = *e;
    std::printf("\nOpenCV's backbone against ours on this frame, max |a - b| / max |b|:");
    for (auto it = agreement.begin(); it != agreement.end(); ++it)
      std::printf(" %s %.2g", it.key().c_str(), it->get<double>());
    std::printf("\n");
  }
  if (!json_out.empty()) {
    nlohmann::json j;
    j["label"] = label;
    j["model"] = model;
    j["frame"] = frame.source;
    j["image_size"] = size;
    j["threads"] = threads;
    j["iterations"] = iterations;
    j["warmup"] = warmup;
    j["arena_bytes"] = plan.arena_bytes;
    j["arena_lower_bound_bytes"] = plan.peak_bytes;
    j["weight_bytes"] = weight_bytes;
    j["steps"] = step_names.size();
    j["pose_arena_bytes"] = pose_plan.arena_bytes;
    j["pose_parts_planned"] = pose_parts;
    j["pose_parts_live"] = live_parts;
    j["detections"] = detections;
    j["part_masks"] = part_masks;
    for (const StageTiming& s : t.stages) j["stages"].push_back({{"name", s.name}, {"steps", s.steps}, {"ms", s.median_ms}});
    j["whole_ms"] = t.whole_ms;
    j["spans"] = spans;
    j["opencv"] = {{"version", CV_VERSION}, {"spans", opencv}, {"backbone_max_relative_error", agreement}};
    // Every frame's figures, so that report.py can pool rounds run at different times.
    nlohmann::json samples = {{"stages", nlohmann::json::object()}, {"whole", nlohmann::json::array()},
                              {"spans", nlohmann::json::object()}};
    for (const std::vector<int64_t>& it : timed) {
      const FrameTiming one = summarize(stages, {it});
      for (const StageTiming& s : one.stages) samples["stages"][s.name].push_back(s.median_ms);
      samples["whole"].push_back(one.whole_ms);
      const nlohmann::json one_spans = our_spans(one, step_names);
      for (auto it2 = one_spans.begin(); it2 != one_spans.end(); ++it2) samples["spans"][it2.key()].push_back(*it2);
    }
    j["samples"] = samples;
    for (const PeerRun& p : peers) j["opencv"]["samples"][p.span] = p.ms;
    std::ofstream out(json_out);
    out << j.dump(1) << "\n";
    if (!out) return fail(kRunFailed, json_out + ": cannot write");
  }
  return 0;
}
