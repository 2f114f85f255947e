// dfgap-edge replay: recorded frames (a dataset split, a recording, an image folder) through the
// same loop and PLC publishing as run, every frame in order, leaving the evaluator's predictions
// and overlays and printing a summary; scored when the ground truth is known.
#include <cstdio>
#include <fstream>
#include <memory>
#include <thread>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <spdlog/spdlog.h>

#include "app/edge/commands.h"
#include "app/edge/plc_interface.h"
#include "app/edge/publisher.h"
#include "app/edge/results_writer.h"
#include "app/edge/service.h"
#include "app/edge/clock.h"
#include "app/edge/scoring.h"
#include "app/edge/status_feed.h"
#include "app/edge/status_page_start.h"
#include "app/edge/status_server.h"
#include "hal/camera/replay_source.h"
#include "hal/camera/rgb_conversion.h"

namespace dfgap::edge {
namespace {

struct ReplayInput {
  std::filesystem::path path;
  std::unique_ptr<camera::ReplaySource> source;
  bool split = false;
  std::optional<std::array<double, 4>> intrinsics;  // a split's metafile camera
};

bool is_split(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::is_regular_file(p / "index.txt", ec) && std::filesystem::is_directory(p / "rgb", ec);
}

// The camera of a split's first view (the synthetic benchmark renders every view with one).
Result<std::array<double, 4>> split_intrinsics(const std::filesystem::path& split) {
  std::ifstream index(split / "index.txt");
  std::string name;
  if (!std::getline(index, name) || name.empty()) return Error{(split / "index.txt").string() + ": no view"};
  const std::filesystem::path meta = split / "metafile" / (name + ".json");
  std::ifstream in(meta);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.contains("camera_intrinsic") || !j["camera_intrinsic"].is_array() ||
      j["camera_intrinsic"].size() != 9)
    return Error{meta.string() + ": no camera_intrinsic (9 numbers)"};
  const auto& k = j["camera_intrinsic"];
  return std::array<double, 4>{k[0].get<double>(), k[4].get<double>(), k[2].get<double>(), k[5].get<double>()};
}

Result<std::vector<std::string>> read_names(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) return Error{path.string() + ": cannot read the view names"};
  std::vector<std::string> names;
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) names.push_back(line);
  return names;
}

}  // namespace

int replay_command(const ReplayArgs& args) {
  std::optional<EdgeConfig> configured = configure(args.common);
  if (!configured) return 2;
  EdgeConfig config = *configured;
  cv::setNumThreads(0);  // OpenCV's TBB scheduler allocates now and then (hal/camera/rgb_conversion.h)
  config.modbus.tcp_enabled = config.modbus.tcp_enabled && args.modbus;
  if (!args.model.empty()) config.model.path = args.model;
  if (args.modbus_port) config.modbus.tcp.port = static_cast<uint16_t>(*args.modbus_port);
  if (!args.modbus) config.modbus.rtu.device.clear();
  if (args.status_port) {
    if (*args.status_port < 0 || *args.status_port > 65535) {
      spdlog::error("replay: --status-port {} is not within 0..65535", *args.status_port);
      return 2;
    }
    config.status_page.enabled = true;
    config.status_page.port = *args.status_port;
  }
  if (args.hold && !config.status_page.enabled) {
    spdlog::error("replay: --hold keeps the status page up, but it is not enabled (--status-port, or status_page.enabled)");
    return 2;
  }

  std::vector<ReplayInput> inputs;
  std::vector<std::filesystem::path> gt = args.gt;
  for (const auto& p : args.inputs) {
    ReplayInput in;
    in.path = p;
    in.split = is_split(p);
    camera::ReplayConfig rc;
    rc.path = in.split ? p / "rgb" : p;
    rc.paced = config.camera.options.paced;
    rc.image_fps = config.camera.options.fps;
    rc.log = [](const std::string& line) { spdlog::warn("replay: {}", line); };
    auto src = camera::ReplaySource::open(rc);
    if (!src) {
      spdlog::error("{}", src.error().message);
      return 2;
    }
    in.source = std::move(*src);
    if (in.split) {
      auto k = split_intrinsics(p);
      if (!k) {
        spdlog::error("{}", k.error().message);
        return 2;
      }
      in.intrinsics = *k;
      gt.push_back(p);
    }
    inputs.push_back(std::move(in));
  }
  if (inputs.empty()) {
    spdlog::error("replay: no input");
    return 2;
  }
  std::vector<std::string> names;
  if (!args.names.empty()) {
    auto n = read_names(args.names);
    if (!n) {
      spdlog::error("{}", n.error().message);
      return 2;
    }
    names = std::move(*n);
  }
  const camera::FrameFormat format = inputs[0].source->format();
  std::optional<std::array<double, 4>> intrinsics = configured_intrinsics(config);
  if (!intrinsics) intrinsics = inputs[0].intrinsics;
  for (const auto& in : inputs) {
    const camera::FrameFormat f = in.source->format();
    if (f.width != format.width || f.height != format.height) {
      spdlog::error("replay: {} is {}x{}, {} is {}x{}: one frame size per replay", in.path.string(), f.width,
                    f.height, inputs[0].path.string(), format.width, format.height);
      return 2;
    }
    if (in.intrinsics && intrinsics && *in.intrinsics != *intrinsics)
      spdlog::warn("replay: {} has another camera than the one the pose stage is built for", in.path.string());
  }

  auto plc = start_plc_interface(config);
  if (!plc) {
    spdlog::error("{}", plc.error().message);
    return 2;
  }
  auto perception = Perception::create(perception_options(config, int(format.width), int(format.height), intrinsics));
  if (!perception) {
    spdlog::error("{}", perception.error().message);
    return 2;
  }
  spdlog::info("model {}", (*perception)->describe());
  if (!(*perception)->has_pose()) spdlog::warn("no pose stage (the model has none, or the camera is not calibrated)");
  auto converter = camera::RgbConverter::create();
  if (!converter) {
    spdlog::error("{}", converter.error().message);
    return 2;
  }
  const std::filesystem::path results = args.out / "predictions.jsonl";
  auto writer = ResultsWriter::open(results);
  if (!writer) {
    spdlog::error("{}", writer.error().message);
    return 2;
  }
  plc::PlcHandshake& hs = *(*plc)->handshake;
  Publisher publisher(hs, config.grasp, base_from_camera(config), monotonic_ns());
  hs.set_online(true);

  std::atomic<bool> stop{false};
  install_stop_signals(stop);
  std::unique_ptr<StatusFeed> feed;
  std::shared_ptr<RecentLog> recent_log;
  std::unique_ptr<StatusServer> page;
  if (config.status_page.enabled) {
    feed = std::make_unique<StatusFeed>(int(format.width), int(format.height), config.model.max_parts);
    recent_log = attach_recent_log();
    StatusPageContext context;
    context.mode = "replay";
    context.intrinsics = intrinsics;
    for (const auto& in : inputs) context.camera += (context.camera.empty() ? "" : ", ") + in.path.string();
    auto started = start_status_page(config, **plc, *feed, recent_log.get(), std::move(context));
    if (!started) {
      spdlog::error("{}", started.error().message);
      return 2;
    }
    page = std::move(*started);
  }
  std::vector<int64_t> latencies;
  LoopCounters total;
  size_t ordinal = 0;
  Status sink_error;
  for (auto& in : inputs) {
    if (stop) break;
    LoopOptions lo = loop_options(config);
    lo.trigger = TriggerMode::kFreeRun;
    lo.every_frame = true;
    lo.recorded_timestamps = true;
    lo.latency_window = in.source->frame_count() + 1;
    camera::ReplaySource& src = *in.source;
    if (feed) feed->next_loop();
    EdgeLoop loop(lo, src, **converter, **perception, publisher, hs, nullptr, [&](const FrameResult& r) {
      if (feed) feed->on_frame(r, publisher.last(), monotonic_ns());
      std::string name = src.image_name(r.sequence);
      if (name.empty()) name = ordinal < names.size() ? names[ordinal] : "frame-" + std::to_string(r.sequence);
      ++ordinal;
      if (Status s = (*writer)->write(name, r); !s && sink_error.ok()) sink_error = s;
      if (args.overlays)
        if (Status s = write_overlay(args.out / "overlays", name, r, intrinsics); !s && sink_error.ok()) sink_error = s;
    });
    if (feed) loop.set_pass_hook([&](const LoopProgress& p) { feed->on_pass(p); });
    if (Status s = loop.run(stop); !s) {
      spdlog::error("{}", s.error().message);
      return 1;
    }
    const std::vector<int64_t> l = loop.latencies();
    latencies.insert(latencies.end(), l.begin(), l.end());
    const LoopCounters c = loop.counters();
    total.processed += c.processed;
    total.dropped += c.dropped;
    total.failed += c.failed;
    total.parts += c.parts;
  }
  hs.go_safe();
  if (Status s = (*writer)->close(); !s && sink_error.ok()) sink_error = s;
  if (!sink_error.ok()) {
    spdlog::error("{}", sink_error.error().message);
    return 1;
  }
  const LatencySummary lat = summarize_latencies(latencies);
  std::string score;
  if (!gt.empty()) {
    auto scored = score_predictions(results, gt);
    if (!scored) {
      spdlog::error("{}", scored.error().message);
      return 1;
    }
    score = ", " + *scored;
  }
  std::printf("replay: %llu frames, %llu parts found, %llu failed, latency median %.1f ms p99 %.1f ms%s -> %s\n",
              static_cast<unsigned long long>(total.processed), static_cast<unsigned long long>(total.parts),
              static_cast<unsigned long long>(total.failed), lat.median_ms, lat.p99_ms, score.c_str(),
              results.string().c_str());
  std::fflush(stdout);
  if (feed) feed->set_ended();
  if (page && args.hold && !stop) {
    spdlog::info("replay done; the status page stays up at {} until SIGINT / SIGTERM", page->url());
    while (!stop) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return total.failed ? 1 : 0;
}

}  // namespace dfgap::edge
