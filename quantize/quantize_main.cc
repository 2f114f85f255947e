// dfgap-quantize: the float model file + calibration frames -> the int8 model file the engine
// loads, with a report of every layer's decision (docs/quantization.md).
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "model/engine/ops/xnnpack/thread_pool.h"
#include "quantize/calibration_frames.h"
#include "quantize/calibrator.h"
#include "quantize/float_network.h"
#include "quantize/int8_model.h"
#include "quantize/part_frames.h"
#include "quantize/pose_network.h"

namespace {

using namespace dfgap;
using namespace dfgap::quantize;

int fail(const std::string& message) {
  std::fprintf(stderr, "dfgap-quantize: error: %s\n", message.c_str());
  return 2;
}

// One line on stderr, redrawn in place on a terminal; one line per pass otherwise (logs).
class ProgressBar {
 public:
  explicit ProgressBar(bool quiet) : tty_(!quiet && isatty(STDERR_FILENO)), quiet_(quiet) {}
  void show(const char* pass, size_t done, size_t total) {
    if (quiet_) return;
    if (!tty_) {
      if (done == total) std::fprintf(stderr, "%s: %zu frames\n", pass, total);
      return;
    }
    const int width = 30, filled = static_cast<int>(width * done / std::max<size_t>(total, 1));
    std::fprintf(stderr, "\r%-22s [%s%s] %zu/%zu", pass, std::string(static_cast<size_t>(filled), '#').c_str(),
                 std::string(static_cast<size_t>(width - filled), ' ').c_str(), done, total);
    if (done == total) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }

 private:
  bool tty_, quiet_;
};

// The three passes of one stage's calibrator over its frames (the SQNR pass over the first
// n_sqnr); the stage names the pass in the progress bar and in errors.
Status calibrate(Calibrator& cal, const std::vector<Calibrator::Feed>& feeds, size_t n_sqnr, const std::string& stage,
                 ProgressBar& bar) {
  const size_t n = feeds.size();
  auto frame_error = [&](size_t i, const Status& s) {
    return Error{stage + " calibration frame " + std::to_string(i) + ": " + s.error().message};
  };
  for (size_t i = 0; i < n; ++i) {
    if (Status s = cal.observe_ranges(feeds[i]); !s) return frame_error(i, s);
    bar.show((stage + " 1/3 ranges").c_str(), i + 1, n);
  }
  for (size_t i = 0; i < n; ++i) {
    if (Status s = cal.observe_histograms(feeds[i]); !s) return frame_error(i, s);
    bar.show((stage + " 2/3 histograms").c_str(), i + 1, n);
  }
  cal.choose();
  for (size_t i = 0; i < n_sqnr; ++i) {
    if (Status s = cal.measure_sqnr(feeds[i]); !s) return frame_error(i, s);
    bar.show((stage + " 3/3 layer SQNR").c_str(), i + 1, n_sqnr);
  }
  return Status::Ok();
}

// "fx,fy,cx,cy" -> the intrinsics (the size comes from the frames).
Result<engine::graph::CameraIntrinsics> parse_camera(const std::string& text) {
  engine::graph::CameraIntrinsics c;
  if (std::sscanf(text.c_str(), "%lf,%lf,%lf,%lf", &c.fx, &c.fy, &c.cx, &c.cy) != 4 || !(c.fx > 0) || !(c.fy > 0))
    return Error{"--camera: expected fx,fy,cx,cy in pixels (focal lengths > 0), got '" + text + "'"};
  return c;
}

nlohmann::json sqnr(double db) { return std::isfinite(db) ? nlohmann::json(std::round(db * 100) / 100) : nlohmann::json(db > 0 ? "inf" : "-inf"); }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Quantize a DFGAP float model to int8 with calibration frames (docs/quantization.md)."};
  std::string model, calibration, out, report, name, method_name = "mse";
  size_t frames = 32, sqnr_frames = 8;
  double percentile = 99.99, min_sqnr = 20.0;
  int bins = 2048, threads = 2;
  bool quiet = false;
  app.add_option("--model", model, "The float model file")->required();
  app.add_option("--calibration", calibration,
                 "Calibration frames: a dataset split, a recording, a segment file or a directory of images")
      ->required();
  app.add_option("--out", out, "The int8 model file to write")->required();
  app.add_option("--report", report, "Also write the per-layer report as JSON here");
  app.add_option("--name", name, "meta.name of the int8 model (default: the float model's name + '-int8')");
  app.add_option("--frames", frames, "Calibration frames used for the activation ranges")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--sqnr-frames", sqnr_frames, "Of those, frames used for the per-layer SQNR")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--method", method_name, "Activation range: minmax, percentile or mse")->capture_default_str();
  app.add_option("--percentile", percentile, "percentile: the share of values kept on each side")->check(CLI::Range(50.0, 100.0))->capture_default_str();
  app.add_option("--bins", bins, "Histogram bins per tensor")->check(CLI::Range(16, 1 << 20))->capture_default_str();
  app.add_option("--min-sqnr-db", min_sqnr, "Layers whose int8 SQNR is below this stay float")->capture_default_str();
  app.add_option("--threads", threads, "Threads of the float graph's XNNPACK pool")->check(CLI::Range(1, 64))->capture_default_str();
  std::string camera_text;
  int max_parts = 16;
  app.add_option("--camera", camera_text,
                 "fx,fy,cx,cy of the frames' camera, for the pose stage's crops (a recording or images; a dataset "
                 "split's views carry theirs)");
  app.add_option("--max-parts", max_parts, "Parts posed per frame (the pose stage's batch)")->check(CLI::Range(1, 256))->capture_default_str();
  app.add_flag("--quiet", quiet, "No progress bar");
  CLI11_PARSE(app, argc, argv);

  Result<CalibrationMethod> method = parse_calibration_method(method_name);
  if (!method) return fail(method.error().message);
  const CalibrationOptions options{*method, percentile, bins};

  Result<engine::ops::xnn::ThreadPool> pool = engine::ops::xnn::ThreadPool::create(static_cast<size_t>(threads));
  if (!pool) return fail(pool.error().message);
  Result<std::vector<RgbFrame>> rgb = load_calibration_rgb(calibration, frames);
  if (!rgb) return fail(rgb.error().message);
  const int width = rgb->front().width, height = rgb->front().height;
  for (const RgbFrame& f : *rgb)
    if (f.width != width || f.height != height) return fail(calibration + ": the calibration frames differ in size");
  const bool split = is_dataset_split(calibration);
  Result<engine::ModelFile> config_file = engine::ModelFile::open(model);
  if (!config_file) return fail(config_file.error().message);
  const bool has_pose = config_file->config().contains("pose");
  // The segmentation's own part masks are the pose stage's parts where there is no ground truth.
  const engine::graph::PartMaskOptions part_options{max_parts, height, width};
  Result<FloatNetwork> net = build_float_network(model, &*pool, false, has_pose && !split ? &part_options : nullptr);
  if (!net) return fail(net.error().message);
  const size_t n = rgb->size(), n_sqnr = std::min(sqnr_frames, n);
  std::vector<std::vector<float>> images;
  for (const RgbFrame& f : *rgb) images.push_back(network_input(f.rgb.data(), f.width, f.height, net->image_size));
  ProgressBar bar(quiet);

  Calibrator cal(net->graph, net->image, net->layers, options);
  std::vector<Calibrator::Feed> seg_feeds;
  for (const std::vector<float>& image : images)
    seg_feeds.push_back([&net, &image](const engine::graph::Graph& g) -> Status {
      const engine::Tensor& in = g.tensor(net->image);
      if (image.size() != static_cast<size_t>(in.shape.elements())) return Error{"a frame is not the network's input size"};
      std::memcpy(in.data, image.data(), image.size() * sizeof(float));
      return Status::Ok();
    });
  if (Status s = calibrate(cal, seg_feeds, n_sqnr, "segmentation", bar); !s) return fail(s.error().message);
  std::vector<LayerDecision> decisions = cal.decide(min_sqnr);
  const size_t seg_layers = decisions.size();

  // The pose stage: its own float graph from the part crops, calibrated on each frame's parts.
  size_t posed_parts = 0;
  std::string part_source = "none";
  if (has_pose) {
    PartFrames parts;
    if (split) {
      Result<PartFrames> gt = ground_truth_part_frames(calibration, max_parts, frames);
      if (!gt) return fail(gt.error().message);
      parts = std::move(*gt);
      part_source = "ground_truth";
    } else {
      if (camera_text.empty()) return fail("--camera is needed to crop the parts of a recording or images");
      Result<engine::graph::CameraIntrinsics> cam = parse_camera(camera_text);
      if (!cam) return fail(cam.error().message);
      parts.camera = *cam;
      parts.camera.width = width;
      parts.camera.height = height;
      for (const RgbFrame& f : *rgb) {
        Result<PartFrame> pf = segmented_part_frame(*net, f);
        if (!pf) return fail(pf.error().message);
        parts.frames.push_back(std::move(*pf));
      }
      part_source = "segmentation";
    }
    Result<PoseNetwork> pose = build_pose_network(model, &*pool, parts.camera, max_parts);
    if (!pose) return fail(pose.error().message);
    std::vector<Calibrator::Feed> pose_feeds;
    for (const PartFrame& f : parts.frames) {
      posed_parts += static_cast<size_t>(std::min(f.parts(), max_parts));
      pose_feeds.push_back([&pose, &f](const engine::graph::Graph&) { return feed_part_frame(*pose, f); });
    }
    Calibrator pose_cal(pose->graph, pose->layers, options);
    if (Status s = calibrate(pose_cal, pose_feeds, std::min(n_sqnr, pose_feeds.size()), "pose", bar); !s)
      return fail(s.error().message);
    const std::vector<LayerDecision>& pd = pose_cal.decide(min_sqnr);
    decisions.insert(decisions.end(), pd.begin(), pd.end());
  }

  Result<engine::ModelFile> float_file = engine::ModelFile::open(model);
  if (!float_file) return fail(float_file.error().message);
  if (name.empty()) name = float_file->meta().value("name", "dfgap") + "-int8";
  const nlohmann::json calibration_json = {
      {"method", calibration_method_name(*method)}, {"frames", n}, {"sqnr_frames", n_sqnr}, {"bins", bins},
      {"percentile", percentile}, {"min_sqnr_db", min_sqnr},
      {"source", std::filesystem::path(calibration).filename().string()},
      {"pose", {{"parts", part_source}, {"posed_parts", posed_parts}, {"max_parts", max_parts}}}};
  Result<std::string> bytes = make_int8_model(*float_file, decisions, calibration_json, name);
  if (!bytes) return fail(bytes.error().message);
  if (Status s = write_file_atomically(out, *bytes); !s) {
    std::fprintf(stderr, "dfgap-quantize: error: %s\n", s.error().message.c_str());
    return 1;
  }

  size_t int8_layers = 0;
  nlohmann::json rows = nlohmann::json::array();
  for (const LayerDecision& d : decisions) {
    int8_layers += d.int8;
    rows.push_back({{"layer", d.layer.module}, {"kind", d.layer.linear ? "linear" : "conv"}, {"int8", d.int8},
                    {"weights", d.layer.weights.shape.elements()},
                    {"sqnr_db", sqnr(d.sqnr_db)}, {"reason", d.reason},
                    {"input", {{"scale", d.input.scale}, {"zero_point", d.input.zero_point}}},
                    {"output", {{"scale", d.output.scale}, {"zero_point", d.output.zero_point}}},
                    {"zero_range_channels", d.weights.zero_range_channels}, {"saturated_bias", d.weights.saturated_bias}});
  }
  // The float model as the engine holds it (every f16 weight converted to f32), and the int8
  // file's bytes by dtype: what the size target is measured against.
  size_t float32_bytes = 0;
  for (const engine::TensorEntry& e : float_file->entries())
    float32_bytes += e.dtype == engine::DType::kF16 ? e.size * 2 : e.size;
  Result<engine::ModelFile> int8_file = engine::ModelFile::open_bytes(std::as_bytes(std::span(*bytes)), out);
  if (!int8_file) return fail(int8_file.error().message);
  nlohmann::json by_dtype = nlohmann::json::object();
  for (const engine::TensorEntry& e : int8_file->entries())
    by_dtype[e.dtype_name] = by_dtype.value(e.dtype_name, size_t{0}) + e.size;
  const nlohmann::json summary = {{"float_model", model}, {"float_bytes", float_file->file_size()},
                                  {"float32_bytes", float32_bytes}, {"int8_bytes_by_dtype", by_dtype},
                                  {"int8_model", out}, {"int8_bytes", bytes->size()},
                                  {"calibration", calibration_json}, {"layers", rows}};
  if (!report.empty())
    if (Status s = write_file_atomically(report, summary.dump(2) + "\n"); !s) {
      std::fprintf(stderr, "dfgap-quantize: error: %s\n", s.error().message.c_str());
      return 1;
    }
  std::printf("%s: %zu of %zu layers int8 (%s, %zu calibration frames, SQNR threshold %.1f dB)\n", out.c_str(),
              int8_layers, decisions.size(), calibration_method_name(*method), n, min_sqnr);
  std::printf("pose stage: %zu layers, %zu parts posed over the frames (%s part masks)\n",
              decisions.size() - seg_layers, posed_parts, part_source.c_str());
  std::printf("size: %zu bytes, %.1f %% of the float file's %zu (f16), %.1f %% of the float model's %zu as f32\n",
              bytes->size(), 100.0 * static_cast<double>(bytes->size()) / static_cast<double>(float_file->file_size()),
              float_file->file_size(), 100.0 * static_cast<double>(bytes->size()) / static_cast<double>(float32_bytes),
              float32_bytes);
  for (const LayerDecision& d : decisions)
    if (!d.int8) std::printf("float: %s: %s\n", d.layer.module.c_str(), d.reason.c_str());
  return 0;
}
