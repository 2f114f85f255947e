// dfgap-edge run: the service. Camera -> model -> Modbus / GPIO until SIGTERM or SIGINT, then
// the outputs go to their safe state (READY low, no valid result), the recorder closes its
// segment, and the process exits 0.
#include <cstdio>
#include <memory>

#include <opencv2/core.hpp>
#include <spdlog/spdlog.h>

#include "app/edge/clock.h"
#include "app/edge/commands.h"
#include "app/edge/plc_interface.h"
#include "app/edge/publisher.h"
#include "app/edge/results_writer.h"
#include "app/edge/service.h"
#include "app/edge/service_health.h"
#include "app/edge/service_notifier.h"
#include "app/edge/status_feed.h"
#include "app/edge/status_page_start.h"
#include "app/edge/status_server.h"
#include "hal/camera/open_source.h"
#include "hal/camera/rgb_conversion.h"

namespace dfgap::edge {

int run_command(const CommonArgs& common) {
  std::optional<EdgeConfig> configured = configure(common);
  if (!configured) return 2;
  const EdgeConfig& config = *configured;
  cv::setNumThreads(0);  // OpenCV's TBB scheduler allocates now and then (hal/camera/rgb_conversion.h)
  std::atomic<bool> stop{false};
  install_stop_signals(stop);
  const ServiceNotifier notifier;
  if (notifier.enabled())
    spdlog::info("service manager: READY once the first frame came, status lines{}",
                 notifier.keepalive_interval_ns() > 0
                     ? fmt::format(", watchdog keep-alives every {:.1f} s", double(notifier.keepalive_interval_ns()) / 1e9)
                     : std::string());
  const auto status = [&](const std::string& line) { notifier.status(line.c_str()); };

  status("starting the PLC interface");
  auto plc = start_plc_interface(config);
  if (!plc) {
    spdlog::error("{}", plc.error().message);
    status("refused: " + plc.error().message);
    return 2;
  }
  plc::PlcHandshake& hs = *(*plc)->handshake;
  const auto refuse = [&](const std::string& message, plc::ErrorCode code) {
    spdlog::error("{}", message);
    status("refused: " + message);
    hs.set_error(code);
    hs.go_safe();
    return 2;
  };
  camera::SourceOptions so = config.camera.options;
  so.log = [](const std::string& line) { spdlog::warn("camera: {}", line); };
  status("opening the camera " + config.camera.source);
  // A camera that is not there is waited for in this process (the PLC sees ERROR_CODE 1 meanwhile);
  // only one that is there and refuses the configuration ends the service.
  bool camera_absent = false;
  auto source = camera::open_service_source(config.camera.source, so, camera_absent);
  if (!source) return refuse(source.error().message, plc::ErrorCode::kConfig);
  const camera::FrameFormat format = (*source)->format();
  if (camera_absent) hs.set_error(plc::ErrorCode::kCameraLost);
  spdlog::info("camera {}: {}x{} {}", (*source)->description(), format.width, format.height,
               camera::name_of(format.pixel_format));
  const auto intrinsics = configured_intrinsics(config);
  status("loading the model " + config.model.path.string());
  auto perception = Perception::create(perception_options(config, int(format.width), int(format.height), intrinsics));
  if (!perception) return refuse(perception.error().message, plc::ErrorCode::kModelFailed);
  spdlog::info("model {}", (*perception)->describe());
  if (!(*perception)->has_pose()) spdlog::warn("no pose stage (the model has none, or camera.intrinsics is empty)");
  auto converter = camera::RgbConverter::create();
  if (!converter) return refuse(converter.error().message, plc::ErrorCode::kConfig);
  std::unique_ptr<camera::Recorder> recorder;
  if (config.record.enabled) {
    auto r = camera::Recorder::create(config.record.recorder);
    if (!r) return refuse(r.error().message, plc::ErrorCode::kConfig);
    recorder = std::move(*r);
    spdlog::info("recording into {}", config.record.recorder.dir.string());
  }
  std::unique_ptr<ResultsWriter> writer;
  if (!config.output.results.empty()) {
    auto w = ResultsWriter::open(config.output.results);
    if (!w) return refuse(w.error().message, plc::ErrorCode::kConfig);
    writer = std::move(*w);
  }
  Publisher publisher(hs, config.grasp, base_from_camera(config), monotonic_ns());
  // The status page's feed: its frame copy is preallocated here, at the camera's size.
  std::unique_ptr<StatusFeed> feed;
  if (config.status_page.enabled)
    feed = std::make_unique<StatusFeed>(int(format.width), int(format.height), config.model.max_parts);
  const bool files = writer || !config.output.overlays.empty();
  ResultSink sink;
  if (files || feed)
    sink = [&, files](const FrameResult& r) {
      if (feed) feed->on_frame(r, publisher.last(), monotonic_ns());
      if (!files) return;
      const std::string name = "frame-" + std::to_string(r.sequence);
      if (writer)
        if (Status s = writer->write(name, r); !s) spdlog::error("{}", s.error().message);
      if (!config.output.overlays.empty())
        if (Status s = write_overlay(config.output.overlays, name, r, intrinsics); !s)
          spdlog::error("{}", s.error().message);
    };
  LoopOptions lo = loop_options(config);
  // A replayed camera carries its recording's timestamps, not this run's clock.
  lo.recorded_timestamps = config.camera.source.rfind("replay:", 0) == 0;
  EdgeLoop loop(lo, **source, **converter, **perception, publisher, hs, recorder.get(), sink);
  const gpio::PlcGpio* gpio = (*plc)->gpio.get();
  ServiceHealth health(notifier, hs,
                       HealthOptions{.triggered = config.trigger.mode != TriggerMode::kFreeRun,
                                     .trigger_input_failed = [gpio] { return gpio && gpio->trigger_failed(); },
                                     .heartbeat_ms = config.modbus.handshake.heartbeat_ms},
                       stop);
  loop.set_pass_hook([&](const LoopProgress& p) {
    health.on_pass(p, monotonic_ns());
    if (feed) feed->on_pass(p);
  });
  std::shared_ptr<RecentLog> recent_log;
  std::unique_ptr<StatusServer> page;
  if (feed) {
    recent_log = attach_recent_log();
    StatusPageContext context;
    context.mode = "run";
    context.camera = (*source)->description();
    context.intrinsics = intrinsics;
    if (notifier.keepalive_interval_ns() > 0) context.keepalives = [&health] { return health.keepalives(); };
    auto started = start_status_page(config, **plc, *feed, recent_log.get(), std::move(context));
    if (!started) return refuse(started.error().message, plc::ErrorCode::kConfig);
    page = std::move(*started);
  }
  status("waiting for the first frame from the camera " + (*source)->description());
  if (!camera_absent) hs.set_online(true);  // else once its first frame comes (the loop)
  spdlog::info("online: trigger {}", config.trigger.mode == TriggerMode::kFreeRun ? "free-run"
                                     : config.trigger.mode == TriggerMode::kGpio  ? "gpio"
                                                                                   : "modbus");
  // A cell wired by GPIO alone has no PLC to write TRIGGER_ENABLE: its edges would be ignored.
  if (config.trigger.mode == TriggerMode::kGpio && !config.modbus.handshake.trigger_enabled_at_start)
    spdlog::warn("gpio triggers are ignored until a PLC sets TRIGGER_ENABLE over Modbus (CONTROL bit 0); "
                 "modbus.trigger_enabled_at_start = true enables them from the start");
  const Status ran = loop.run(stop);
  notifier.stopping(stop ? "stopping: stop signal, outputs going safe" : "stopping: the source ended");
  hs.go_safe();
  int code = ran.ok() ? 0 : 1;
  if (!ran.ok()) spdlog::error("{}", ran.error().message);
  if (recorder)
    if (Status s = recorder->close(); !s) {
      spdlog::error("recorder: {}", s.error().message);
      code = 1;
    }
  if (writer)
    if (Status s = writer->close(); !s) {
      spdlog::error("{}", s.error().message);
      code = 1;
    }
  const LoopCounters c = loop.counters();
  const LatencySummary l = loop.latency();
  spdlog::info("{}: frames {} (captured {}, dropped {}, failed {}), parts {}, triggers {} (timed out {}), latency "
               "median {:.1f} ms p99 {:.1f} ms; {} watchdog keep-alives; outputs safe",
               stop ? "stopped by signal" : "source ended", c.processed, c.captured, c.dropped, c.failed, c.parts,
               c.triggers, c.trigger_timeouts, l.median_ms, l.p99_ms, health.keepalives());
  return code;
}

}  // namespace dfgap::edge
