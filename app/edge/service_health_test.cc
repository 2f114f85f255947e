// The health check on the real loop, keep-alives to a real notify socket, the shipped int8 model.
// The watchdog guards the loop, not the camera: a paced recording whose camera goes silent for a
// while (frames 5 s apart in the middle) keeps the keep-alives coming, with a status that says the
// camera sends nothing; a source whose next() hangs (a capture thread stuck in a driver) stops them
// and a "stalled" status says why, and they come back when it returns. A timer thread would have
// kept pinging through the hang.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "app/edge/clock.h"
#include "app/edge/loop.h"
#include "app/edge/notify_listener.h"
#include "app/edge/service.h"
#include "app/edge/service_health.h"
#include "app/edge/service_notifier.h"
#include "hal/camera/recorder.h"
#include "hal/camera/replay_source.h"

namespace dfgap::edge {
namespace {

using std::chrono::milliseconds;

constexpr int64_t kFrameGapMs = 100, kSilenceMs = 5000;
// The keep-alive interval here is 0.5 s, against threads that report every 100-200 ms: timing
// verdicts hold on a release build twice as slow or fast, not on a sanitizer's 5-15x. Under
// ASan and TSan the same runs check memory and threads, and the counts only where they are logic.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kTimingVerdicts = false;
#else
constexpr bool kTimingVerdicts = true;
#endif
constexpr int kFramesEachSide = 30;  // 3 s of frames, 5 s of silence (or a hang), 3 s of frames

std::filesystem::path source_dir() {
  const char* d = std::getenv("DFGAP_SOURCE_DIR");
  return d ? d : ".";
}

// silence_ms: the gap between the two halves' frames.
std::filesystem::path recording(const std::filesystem::path& dir, int64_t silence_ms) {
  camera::RecorderConfig rc;
  rc.dir = dir;
  rc.min_free_bytes = 0;
  auto rec = camera::Recorder::create(rc);
  EXPECT_TRUE(rec.ok());
  cv::Mat rgb(320, 320, CV_8UC3);
  cv::randu(rgb, 0, 255);
  int64_t t_ms = 0;
  for (int i = 0; i < 2 * kFramesEachSide; ++i) {
    camera::Frame f;
    f.format = camera::packed_format(320, 320, camera::PixelFormat::kRGB24);
    f.data = std::span<const uint8_t>(rgb.data, rgb.total() * 3);
    f.sequence = uint64_t(i);
    t_ms += i == kFramesEachSide ? silence_ms : kFrameGapMs;
    f.t_monotonic = f.t_driver = milliseconds(t_ms);
    EXPECT_TRUE((*rec)->write(f).ok());
  }
  EXPECT_TRUE((*rec)->close().ok());
  return dir;
}

// A camera whose next() hangs once, for hang_ms, after `after` frames: a capture thread stuck in a
// driver call. The hang is on the loop's own capture thread, as a stuck ioctl would be.
class HangingSource : public camera::FrameSource {
 public:
  HangingSource(camera::FrameSource& inner, uint64_t after, int64_t hang_ms)
      : inner_(inner), after_(after), hang_ms_(hang_ms) {}
  camera::FrameFormat format() const override { return inner_.format(); }
  camera::Grab next(milliseconds timeout, camera::Frame& frame) override {
    if (frames_ == after_ && !hung_) {
      hung_ = true;
      hang_from_ns = monotonic_ns();
      std::this_thread::sleep_for(milliseconds(hang_ms_));
      hang_to_ns = monotonic_ns();
    }
    const camera::Grab g = inner_.next(timeout, frame);
    frames_ += g == camera::Grab::kFrame;
    return g;
  }
  camera::SourceStats stats() const override { return inner_.stats(); }
  std::string description() const override { return "hanging " + inner_.description(); }
  std::atomic<int64_t> hang_from_ns{0}, hang_to_ns{0};

 private:
  camera::FrameSource& inner_;
  const uint64_t after_;
  const int64_t hang_ms_;
  uint64_t frames_ = 0;
  bool hung_ = false;
};

struct Received {
  int64_t t_ns;
  std::string text;
};

struct LoopRun {
  std::vector<Received> received;
  std::vector<int64_t> processed_ns;  // when each frame came out of the model
  int64_t t0 = 0;
};

// A service manager's notify socket in the temporary folder, one per test process and use.
std::unique_ptr<NotifyListener> listen(const char* what, const char* watchdog_usec) {
  auto listener = NotifyListener::bind(
      std::filesystem::temp_directory_path() / ("dfgap-health-" + std::string(what) + "-" + std::to_string(::getpid())),
      watchdog_usec);
  EXPECT_TRUE(listener.ok()) << listener.error().message;
  return listener.ok() ? std::move(*listener) : nullptr;
}

// The real loop over `source` until it ends, with the health check and a notify socket listening.
LoopRun run_loop(camera::FrameSource& source) {
  LoopRun run;
  const auto manager = listen("loop", "1000000");  // keep-alives every 0.5 s
  if (!manager) return run;
  std::mutex mu;
  std::atomic<bool> reading{true};
  std::thread reader([&] {
    while (reading) {
      char buffer[1024];
      const std::string_view message = manager->receive(buffer);
      if (message.empty()) continue;
      std::lock_guard lock(mu);
      run.received.push_back({monotonic_ns(), std::string(message)});
    }
  });
  const ServiceNotifier notifier;

  EdgeConfig config = default_config();
  config.model.path = source_dir() / "model/weights/dfgap-edge-int8.dfgap";
  config.log.stats_interval_s = 0;
  auto perception = Perception::create(perception_options(config, 320, 320, std::nullopt));
  EXPECT_TRUE(perception.ok()) << perception.error().message;
  auto plc = plc::PlcHandshake::create(config.modbus.map, config.modbus.handshake);
  EXPECT_TRUE(plc.ok());
  auto converter = camera::RgbConverter::create();
  EXPECT_TRUE(converter.ok());
  if (perception.ok() && plc.ok() && converter.ok()) {
    Publisher publisher(**plc, config.grasp, std::nullopt, 0);
    std::atomic<bool> stop{false};
    EdgeLoop loop(loop_options(config), source, **converter, **perception, publisher, **plc, nullptr, nullptr);
    ServiceHealth health(notifier, **plc, HealthOptions{.heartbeat_ms = config.modbus.handshake.heartbeat_ms}, stop);
    // Reserved, so the hook does not allocate; read after run() returns.
    run.processed_ns.reserve(2 * kFramesEachSide);
    uint64_t processed = 0;
    loop.set_pass_hook([&](const LoopProgress& p) {
      const int64_t now = monotonic_ns();
      health.on_pass(p, now);
      if (p.processed > processed && run.processed_ns.size() < run.processed_ns.capacity())
        run.processed_ns.push_back(now);
      processed = p.processed;
    });
    run.t0 = monotonic_ns();
    EXPECT_TRUE(loop.run(stop).ok());  // the recording ends
  }
  std::this_thread::sleep_for(milliseconds(200));
  reading = false;
  reader.join();
  return run;
}

// The longest stretch without a frame out of the model, on the health check's own clock.
std::pair<int64_t, int64_t> longest_silence(const LoopRun& run) {
  int64_t from = run.t0, to = run.processed_ns.empty() ? run.t0 : run.processed_ns.front();
  for (size_t i = 1; i < run.processed_ns.size(); ++i)
    if (run.processed_ns[i] - run.processed_ns[i - 1] > to - from)
      from = run.processed_ns[i - 1], to = run.processed_ns[i];
  return {from, to};
}

std::filesystem::path temp_dir(const char* what) {
  const auto dir = std::filesystem::temp_directory_path() / (std::string(what) + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

TEST(ServiceHealth, KeepalivesGoOnWhileTheCameraIsSilent) {
  cv::setNumThreads(0);
  ASSERT_TRUE(setup_logging("warn").ok());
  const auto dir = temp_dir("dfgap-health-");
  camera::ReplayConfig replay;
  replay.path = recording(dir / "rec", kSilenceMs);
  replay.paced = true;
  auto src = camera::ReplaySource::open(replay);
  ASSERT_TRUE(src.ok()) << src.error().message;
  const LoopRun run = run_loop(**src);
  std::filesystem::remove_all(dir);

  ASSERT_GE(run.processed_ns.size(), 2u);
  const auto [silence_from, silence_to] = longest_silence(run);
  // The camera's 5 s gap less a frame's inference on either side.
  ASSERT_GE(silence_to - silence_from, int64_t{3'000'000'000}) << "no silence seen in the loop's progress";
  int ready = 0, during = 0, said_no_frame = 0, stalled = 0;
  for (const Received& r : run.received) {
    ready += r.text.rfind("READY=1", 0) == 0;
    // A frame slower through the model than the 0.5 s interval (a loaded machine) may say so; a
    // stall of a thread, or one blamed on the camera, would be this test's failure.
    if (r.text.find("stalled for") != std::string::npos && r.text.find("through the model") == std::string::npos &&
        ++stalled == 1)
      std::printf("%s\n", r.text.c_str());
    if (r.text.rfind("WATCHDOG=1", 0) != 0 || r.t_ns < silence_from + 600'000'000 || r.t_ns > silence_to) continue;
    ++during;
    if (r.text.find("serving without a camera (no frame since the last report)") != std::string::npos && ++said_no_frame == 1)
      std::printf("%s\n", r.text.c_str());
  }
  std::printf("%d keep-alives while the camera was silent for %.1f s\n", during,
              double(silence_to - silence_from) / 1e9);
  EXPECT_EQ(ready, 1);
  EXPECT_GE(said_no_frame, 1);
  if (!kTimingVerdicts) return;
  EXPECT_GE(during, 4);  // every 0.5 s over at least 2.4 s
  EXPECT_EQ(stalled, 0);
}

TEST(ServiceHealth, KeepalivesStopWhileTheCaptureThreadHangsAndComeBackAfter) {
  cv::setNumThreads(0);
  ASSERT_TRUE(setup_logging("warn").ok());
  const auto dir = temp_dir("dfgap-health-hang-");
  camera::ReplayConfig replay;
  // The hang covers the recording's gap, so the paced frames after it are due after it too.
  replay.path = recording(dir / "rec", kSilenceMs);
  replay.paced = true;
  auto src = camera::ReplaySource::open(replay);
  ASSERT_TRUE(src.ok()) << src.error().message;
  HangingSource hanging(**src, kFramesEachSide, kSilenceMs);
  const LoopRun run = run_loop(hanging);
  std::filesystem::remove_all(dir);

  const int64_t hang_from = hanging.hang_from_ns, hang_to = hanging.hang_to_ns;
  ASSERT_GT(hang_to, hang_from) << "the source never hung";
  std::vector<int64_t> before, during, after;
  int stalled = 0;
  for (const Received& r : run.received) {
    if (r.text.find("stalled for") != std::string::npos &&
        r.text.find("the capture thread is stuck") != std::string::npos && ++stalled == 1)
      std::printf("%s\n", r.text.c_str());
    if (r.text.rfind("WATCHDOG=1", 0) != 0) continue;
    // The first keep-alive in the hang may report the progress made just before it began (it
    // comes up to an interval and a pass later); any other inside it would be one without progress.
    const bool reports_last_progress = r.t_ns >= hang_from && r.t_ns < hang_from + 700'000'000 &&
                                       (before.empty() || before.back() < hang_from);
    (r.t_ns < hang_from || reports_last_progress ? before : r.t_ns < hang_to ? during : after).push_back(r.t_ns);
  }
  std::printf("keep-alives: %zu before the hang, %zu during its %.1f s, %zu after; %d stall status lines\n",
              before.size(), during.size(), double(hang_to - hang_from) / 1e9, after.size(), stalled);
  EXPECT_GE(stalled, 2);  // at most one an interval, over 5 s
  EXPECT_GE(after.size(), 1u);
  if (!kTimingVerdicts) return;
  EXPECT_GE(before.size(), 3u);
  EXPECT_EQ(during.size(), 0u);
  EXPECT_GE(after.size(), 2u);
}

// Triggered and idle: the inference thread's empty trigger waits keep the keep-alives going, until
// the trigger input dies (a GPIO trigger thread ended on an error): no trigger can come any more,
// so they stop and a status line says why. The loop's passes are given by hand; the notifier and
// its socket, the handshake and its heartbeat are the real ones.
TEST(ServiceHealth, EmptyTriggerWaitsStopCountingWhenTheTriggerInputFails) {
  const auto manager = listen("gpio", "400000");  // keep-alives every 0.2 s
  ASSERT_TRUE(manager);
  const auto drain = [&] { return manager->drain(); };
  const ServiceNotifier notifier;  // sd_notify reads NOTIFY_SOCKET on each send: unset at the end

  plc::HandshakeConfig hc;
  hc.heartbeat_ms = 20;
  auto plc = plc::PlcHandshake::create({}, hc);
  ASSERT_TRUE(plc.ok()) << plc.error().message;
  std::atomic<bool> stop{false}, input_failed{false};
  ServiceHealth health(notifier, **plc,
                       HealthOptions{.triggered = true,
                                     .trigger_input_failed = [&] { return input_failed.load(); },
                                     .heartbeat_ms = hc.heartbeat_ms},
                       stop);
  LoopProgress p;
  // The camera streams and the inference thread comes back from a trigger wait every 100 ms; no
  // trigger comes, so nothing goes through the model.
  const auto idle_for = [&](milliseconds how_long) {
    const int64_t end = monotonic_ns() + how_long.count() * 1000000;
    while (monotonic_ns() < end) {
      ++p.captured;
      ++p.capture_passes;
      ++p.inference_passes;
      health.on_pass(p, monotonic_ns());
      std::this_thread::sleep_for(milliseconds(20));
    }
  };
  idle_for(milliseconds(1200));
  const uint64_t while_alive = health.keepalives();
  const auto alive_messages = drain();
  input_failed = true;
  idle_for(milliseconds(1200));
  const uint64_t after_failure = health.keepalives() - while_alive;
  const auto failed_messages = drain();

  EXPECT_GE(while_alive, 3u);  // about 6 in 1.2 s at 0.2 s
  EXPECT_EQ(after_failure, 0u);
  ASSERT_FALSE(alive_messages.empty());
  EXPECT_EQ(alive_messages.front().rfind("READY=1", 0), 0u) << alive_messages.front();
  bool said_why = false;
  for (const std::string& m : failed_messages) {
    EXPECT_EQ(m.find("WATCHDOG=1"), std::string::npos) << m;
    said_why = said_why || (m.find("stalled for") != std::string::npos &&
                                m.find("GPIO trigger input failed") != std::string::npos);
  }
  EXPECT_TRUE(said_why) << failed_messages.size() << " messages";
}

// The status lines of a health check fed `pass` every 20 ms for 1.2 s after READY, with the real
// notifier and handshake (keep-alives every 0.2 s); the passes are given by hand.
template <class Pass>
std::vector<std::string> statuses_after_ready(LoopProgress p, Pass pass) {
  const auto manager = listen("by-hand", "400000");  // keep-alives every 0.2 s
  if (!manager) return {};
  const ServiceNotifier notifier;
  plc::HandshakeConfig hc;
  hc.heartbeat_ms = 20;
  auto plc = plc::PlcHandshake::create({}, hc);
  EXPECT_TRUE(plc.ok()) << plc.error().message;
  if (!plc.ok()) return {};
  std::atomic<bool> stop{false};
  ServiceHealth health(notifier, **plc, HealthOptions{.heartbeat_ms = hc.heartbeat_ms}, stop);
  p.captured = p.capture_passes = p.inference_passes = p.processed = 1;
  health.on_pass(p, monotonic_ns());  // READY
  const int64_t end = monotonic_ns() + 1'200'000'000;
  while (monotonic_ns() < end) {
    pass(p);
    health.on_pass(p, monotonic_ns());
    std::this_thread::sleep_for(milliseconds(20));
  }
  std::this_thread::sleep_for(milliseconds(200));  // the notifier's thread sends
  std::vector<std::string> out;
  for (std::string& m : manager->drain())
    if (m.rfind("STATUS=stalled", 0) == 0) out.push_back(std::move(m));
  return out;
}

// The camera gone quiet while the last frame is still in a slow model (longer than the keep-alive
// interval, as under a sanitizer): the health check names the model, not a stuck inference thread.
TEST(ServiceHealth, AFrameLongInTheModelIsNotCalledAStuckThread) {
  LoopProgress p;
  p.frame_in_model = true;
  const auto stalls = statuses_after_ready(p, [](LoopProgress& q) { ++q.capture_passes; });
  ASSERT_FALSE(stalls.empty());
  for (const std::string& m : stalls) EXPECT_NE(m.find("no frame through the model"), std::string::npos) << m;
}

// Replay of every frame: the capture thread holds a frame and waits for a slot while the model
// is slow. That is the model's stall, not a capture thread stuck in the camera.
TEST(ServiceHealth, ACaptureThreadWaitingForASlotIsNotCalledStuckInTheCamera) {
  LoopProgress p;
  p.frame_in_model = true;
  p.capture_waits_for_slot = true;
  const auto stalls = statuses_after_ready(p, [](LoopProgress&) {});
  ASSERT_FALSE(stalls.empty());
  for (const std::string& m : stalls) EXPECT_NE(m.find("no frame through the model"), std::string::npos) << m;
}

}  // namespace
}  // namespace dfgap::edge
