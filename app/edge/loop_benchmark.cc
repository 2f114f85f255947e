// The loop's overhead beyond inference (issue #8: goal 3 % or less of the frame time), with
// Google Benchmark. A raw RGB24 recording of the shipped views loops unpaced through the whole
// service loop in its latest-frame mode, so the inference thread is never idle for want of a
// frame: the frame time is wall time / frames through the model, and the overhead is the part of
// it the model (preprocess + segmentation + pose, timed inside Perception::run) does not explain.
// Capture (conversion) and publishing run on their own threads; their per-frame times are
// reported as fractions of the frame time too. Model alone: Perception::run in a tight loop.
// LoopWithPage: the same with the status page attached (its feed on the publishing thread, its
// renderer drawing and encoding every new frame) and a browser's requests (status.json twice a
// second, frame.jpg for each new frame, as the page's script does); the page's cost is its
// overhead ratio minus Loop's, printed at the end (issue #20: 1 % or less).
//
//   build/app/edge/dfgap-edge-bench [--frames N] [--threads T] [benchmark flags]
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <unistd.h>

#include "app/edge/clock.h"
#include "app/edge/fixture_recording.h"
#include "app/edge/loop.h"
#include "app/edge/service.h"
#include "app/edge/status_feed.h"
#include "app/edge/status_server.h"
#include "hal/camera/replay_source.h"

// Last: it brings in <resolv.h>, whose _res macro breaks Eigen's headers included after it.
#include <httplib.h>

namespace dfgap::edge {
namespace {

int g_frames = 8, g_threads = 1;
double g_overhead[2][2] = {{-1, -1}, {-1, -1}};  // [paced][page]: the Loop runs' overhead ratios

std::filesystem::path source_dir() {
  const char* d = std::getenv("DFGAP_SOURCE_DIR");
  return d ? d : ".";
}

std::vector<cv::Mat> fixture_views() {
  std::vector<cv::Mat> out;
  for (const char* split : {"test-seen", "test-unseen"}) {
    std::vector<std::filesystem::path> images;
    for (const auto& e : std::filesystem::directory_iterator(source_dir() / "tests/fixtures/tiny" / split / "rgb"))
      images.push_back(e.path());
    std::sort(images.begin(), images.end());
    for (const auto& p : images) {
      cv::Mat rgb;
      cv::cvtColor(cv::imread(p.string(), cv::IMREAD_COLOR), rgb, cv::COLOR_BGR2RGB);
      out.push_back(rgb);
    }
  }
  return out;
}

EdgeConfig bench_config() {
  EdgeConfig c = default_config();
  c.model.path = source_dir() / "model/weights/dfgap-edge-int8.dfgap";
  c.model.score_threshold = 0.01;  // 16 part masks and poses a frame: the worst case the arena holds
  c.model.threads = g_threads;
  c.log.stats_interval_s = 0;
  return c;
}

const std::array<double, 4> kIntrinsics{507.455168378114, 507.455168378114, 159.5, 159.5};

void BM_ModelOnly(benchmark::State& state) {
  const auto views = fixture_views();
  auto p = Perception::create(perception_options(bench_config(), 320, 320, kIntrinsics));
  if (!p) return state.SkipWithError(p.error().message.c_str());
  FrameResult r = make_frame_result(320, 320, 16);
  size_t i = 0;
  double model_ns = 0;
  for (auto _ : state) {
    const cv::Mat& v = views[i++ % views.size()];
    if (!(*p)->run(std::span<const uint8_t>(v.data, v.total() * 3), r).ok()) return state.SkipWithError("run");
    model_ns += double(r.times.preprocess + r.times.segmentation + r.times.pose);
  }
  state.counters["model_ms"] = model_ns / double(state.iterations()) / 1e6;
}

void run_loop(benchmark::State& state, bool with_page) {
  cv::setNumThreads(0);
  const auto dir = std::filesystem::temp_directory_path() / ("dfgap-edge-bench-" + std::to_string(::getpid()));
  if (auto written = write_fixture_recording(source_dir(), dir, 33333); !written)  // 30 fps
    return state.SkipWithError(written.error().message.c_str());
  const EdgeConfig config = bench_config();
  auto perception = Perception::create(perception_options(config, 320, 320, kIntrinsics));
  if (!perception) return state.SkipWithError(perception.error().message.c_str());
  auto plc = plc::PlcHandshake::create(config.modbus.map, config.modbus.handshake);
  auto converter = camera::RgbConverter::create();
  if (!plc || !converter) return state.SkipWithError("set-up");
  (*plc)->set_online(true);
  Publisher publisher(**plc, config.grasp, base_from_camera(config), 0);
  std::unique_ptr<StatusFeed> feed;
  std::unique_ptr<StatusServer> page;
  std::atomic<bool> browsing{true};
  std::atomic<int> jpegs{0};
  std::thread browser;
  if (with_page) {
    feed = std::make_unique<StatusFeed>(320, 320, config.model.max_parts);
    StatusPageConfig pc;
    pc.enabled = true;
    pc.port = 0;
    StatusSources sources;
    sources.feed = feed.get();
    sources.plc = plc->get();
    sources.mode = "bench";
    sources.intrinsics = kIntrinsics;
    auto started = StatusServer::start(pc, sources);
    if (!started) return state.SkipWithError(started.error().message.c_str());
    page = std::move(*started);
    browser = std::thread([&, port = page->port()] {
      httplib::Client client("127.0.0.1", port);
      uint64_t shown = 0;
      while (browsing) {
        if (auto res = client.Get("/status.json"); res && res->status == 200) {
          const size_t at = res->body.find("\"id\":");
          const uint64_t id = at == std::string::npos ? 0 : std::strtoull(res->body.c_str() + at + 5, nullptr, 10);
          if (id != shown && client.Get("/frame.jpg")) {
            shown = id;
            ++jpegs;
          }
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(500));
      }
    });
  }
  double frame_ms = 0, model_ms = 0, capture_ms = 0, publish_ms = 0, feed_ms = 0, frames = 0;
  for (auto _ : state) {
    camera::ReplayConfig rc;
    rc.path = dir;
    rc.loop = true;
    rc.paced = state.range(0) != 0;
    auto src = camera::ReplaySource::open(rc);
    if (!src) return state.SkipWithError(src.error().message.c_str());
    std::atomic<bool> stop{false};
    std::atomic<int> seen{0};
    double model = 0, capture = 0, publish = 0, fed = 0;
    int64_t t_first = 0, t_last = 0;
    // The first frame warms up (first-run page faults, XNNPACK's first setup): timed from its end.
    EdgeLoop loop(loop_options(config), **src, **converter, **perception, publisher, **plc, nullptr,
                  [&](const FrameResult& r) {
                    if (feed) {
                      const int64_t t0 = monotonic_ns();
                      feed->on_frame(r, publisher.last(), t0);
                      if (seen > 0) fed += double(monotonic_ns() - t0);
                    }
                    const int n = ++seen;
                    if (n == 1) {
                      t_first = monotonic_ns();
                      return;
                    }
                    model += double(r.times.preprocess + r.times.segmentation + r.times.pose);
                    capture += double(r.times.capture);
                    publish += double(r.times.publish);
                    t_last = monotonic_ns();
                    if (n == g_frames + 1) stop = true;
                  });
    if (feed) loop.set_pass_hook([&](const LoopProgress& p) { feed->on_pass(p); });
    if (!loop.run(stop).ok()) return state.SkipWithError("loop");
    const int n = std::min(seen.load(), g_frames + 1) - 1;
    state.SetIterationTime(double(t_last - t_first) / 1e9);
    frame_ms += double(t_last - t_first) / 1e6 / n;
    model_ms += model / 1e6 / n;
    capture_ms += capture / 1e6 / n;
    publish_ms += publish / 1e6 / n;
    feed_ms += fed / 1e6 / n;
    frames += n;
  }
  browsing = false;
  if (browser.joinable()) browser.join();
  page.reset();
  const double it = double(state.iterations());
  state.counters["frames"] = frames;
  state.counters["frame_ms"] = frame_ms / it;
  state.counters["model_ms"] = model_ms / it;
  state.counters["overhead_ratio"] = 1.0 - model_ms / frame_ms;
  state.counters["capture_ratio"] = capture_ms / frame_ms;
  state.counters["publish_ratio"] = publish_ms / frame_ms;
  if (with_page) {
    state.counters["feed_ratio"] = feed_ms / frame_ms;  // the hand-off on the publishing thread
    state.counters["jpegs_fetched"] = jpegs.load();
  }
  g_overhead[state.range(0) != 0][with_page] = 1.0 - model_ms / frame_ms;
  std::filesystem::remove_all(dir);
}

void BM_Loop(benchmark::State& state) { run_loop(state, false); }
void BM_LoopWithPage(benchmark::State& state) { run_loop(state, true); }

}  // namespace
}  // namespace dfgap::edge

int main(int argc, char** argv) {
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    if (i + 1 < argc && std::strcmp(argv[i], "--frames") == 0) dfgap::edge::g_frames = std::max(1, std::atoi(argv[++i]));
    else if (i + 1 < argc && std::strcmp(argv[i], "--threads") == 0) dfgap::edge::g_threads = std::max(0, std::atoi(argv[++i]));
    else rest.push_back(argv[i]);
  }
  int n = static_cast<int>(rest.size());
  dfgap::edge::setup_logging("warn").ok();
  benchmark::RegisterBenchmark("ModelOnly", dfgap::edge::BM_ModelOnly)->Unit(benchmark::kMillisecond)->Iterations(dfgap::edge::g_frames);
  // Arg 0: the replay as fast as it reads (the capture thread converts without pause); arg 1:
  // paced like a camera, 30 frames a second (the last frame of the loop runs straight into the first).
  benchmark::RegisterBenchmark("Loop", dfgap::edge::BM_Loop)->Unit(benchmark::kMillisecond)->UseManualTime()
      ->Iterations(1)->Arg(0)->Arg(1);
  benchmark::RegisterBenchmark("LoopWithPage", dfgap::edge::BM_LoopWithPage)->Unit(benchmark::kMillisecond)
      ->UseManualTime()->Iterations(1)->Arg(0)->Arg(1);
  benchmark::Initialize(&n, rest.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  for (int paced = 0; paced < 2; ++paced) {
    const double without = dfgap::edge::g_overhead[paced][0], with = dfgap::edge::g_overhead[paced][1];
    if (without < 0 || with < 0) continue;
    std::printf("status page with a browser attached, %s: overhead beyond inference %.2f %% with the page, %.2f %% "
                "without; the page's share of the frame time %.2f %% (goal: 1 %% or less)\n",
                paced ? "paced at 30 fps" : "replay unpaced", 100 * with, 100 * without, 100 * (with - without));
  }
  return 0;
}
