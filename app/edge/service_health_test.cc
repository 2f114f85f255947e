// The health check on the real loop: a paced recording whose camera goes silent for a while
// (frames 5 s apart in the middle) through the shipped int8 model, keep-alives to a real notify
// socket. While frames flow keep-alives come at the interval; while the camera is silent the
// process and its threads run on but none comes, a "stalled" status says why; they come back
// with the frames. A timer thread would have kept pinging through the silence.
#include <sys/socket.h>
#include <sys/un.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "app/edge/clock.h"
#include "app/edge/loop.h"
#include "app/edge/service.h"
#include "app/edge/service_health.h"
#include "app/edge/service_notifier.h"
#include "common/unique_fd.h"
#include "hal/camera/recorder.h"
#include "hal/camera/replay_source.h"

namespace dfgap::edge {
namespace {

using std::chrono::milliseconds;

constexpr int64_t kFrameGapMs = 100, kSilenceMs = 5000;
constexpr int kFramesEachSide = 30;  // 3 s of frames, 5 s of silence, 3 s of frames

std::filesystem::path source_dir() {
  const char* d = std::getenv("DFGAP_SOURCE_DIR");
  return d ? d : ".";
}

std::filesystem::path silent_camera_recording(const std::filesystem::path& dir) {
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
    t_ms += i == kFramesEachSide ? kSilenceMs : kFrameGapMs;
    f.t_monotonic = f.t_driver = milliseconds(t_ms);
    EXPECT_TRUE((*rec)->write(f).ok());
  }
  EXPECT_TRUE((*rec)->close().ok());
  return dir;
}

struct Received {
  int64_t t_ns;
  std::string text;
};

TEST(ServiceHealth, KeepalivesStopWhileTheCameraIsSilentAndComeBackWithItsFrames) {
  cv::setNumThreads(0);
  ASSERT_TRUE(setup_logging("warn").ok());
  const auto dir = std::filesystem::temp_directory_path() / ("dfgap-health-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  camera::ReplayConfig replay;
  replay.path = silent_camera_recording(dir / "rec");
  replay.paced = true;
  auto src = camera::ReplaySource::open(replay);
  ASSERT_TRUE(src.ok()) << src.error().message;

  const std::string socket_path = (dir / "notify").string();
  UniqueFd manager(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0));
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::snprintf(address.sun_path, sizeof address.sun_path, "%s", socket_path.c_str());
  ASSERT_EQ(::bind(manager.get(), reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  const timeval wait{0, 100000};
  ASSERT_EQ(::setsockopt(manager.get(), SOL_SOCKET, SO_RCVTIMEO, &wait, sizeof wait), 0);
  std::mutex mu;
  std::vector<Received> received;
  std::atomic<bool> reading{true};
  std::thread reader([&] {
    char message[1024];
    while (reading) {
      const ssize_t got = ::recv(manager.get(), message, sizeof message - 1, 0);
      if (got <= 0) continue;
      std::lock_guard lock(mu);
      received.push_back({monotonic_ns(), std::string(message, size_t(got))});
    }
  });
  ::setenv("NOTIFY_SOCKET", socket_path.c_str(), 1);
  ::setenv("WATCHDOG_USEC", "1000000", 1);  // keep-alives every 0.5 s
  const ServiceNotifier notifier;

  EdgeConfig config = default_config();
  config.model.path = source_dir() / "model/weights/dfgap-edge-int8.dfgap";
  config.log.stats_interval_s = 0;
  auto perception = Perception::create(perception_options(config, 320, 320, std::nullopt));
  ASSERT_TRUE(perception.ok()) << perception.error().message;
  auto plc = plc::PlcHandshake::create(config.modbus.map, config.modbus.handshake);
  ASSERT_TRUE(plc.ok());
  auto converter = camera::RgbConverter::create();
  ASSERT_TRUE(converter.ok());
  Publisher publisher(**plc, config.grasp, std::nullopt, 0);
  std::atomic<bool> stop{false};
  EdgeLoop loop(loop_options(config), **src, **converter, **perception, publisher, **plc, nullptr, nullptr);
  ServiceHealth health(notifier, **plc, HealthOptions{.heartbeat_ms = config.modbus.handshake.heartbeat_ms}, stop);
  // When each frame came out of the model (the publishing thread writes, this one reads after
  // run() returns; reserved, so the hook does not allocate).
  std::vector<int64_t> processed_ns;
  processed_ns.reserve(2 * kFramesEachSide);
  uint64_t processed = 0;
  loop.set_pass_hook([&](const LoopProgress& p) {
    const int64_t now = monotonic_ns();
    health.on_pass(p, now);
    if (p.processed > processed && processed_ns.size() < processed_ns.capacity()) processed_ns.push_back(now);
    processed = p.processed;
  });
  const int64_t t0 = monotonic_ns();
  ASSERT_TRUE(loop.run(stop).ok());  // the recording ends
  std::this_thread::sleep_for(milliseconds(200));
  reading = false;
  reader.join();
  ::unsetenv("NOTIFY_SOCKET");
  ::unsetenv("WATCHDOG_USEC");
  std::filesystem::remove_all(dir);

  // The silence as the health check sees it, on its own clock: the longest stretch without a
  // frame out of the model. It starts when the last frame before the camera's gap is out (later
  // than its capture by a frame's inference time) and ends when the first one after it is out,
  // so it holds whatever the machine's speed, the pacing's origin or the frames the latest-frame
  // policy dropped.
  ASSERT_GE(processed_ns.size(), 2u);
  int64_t silence_from = t0, silence_to = processed_ns.front();
  for (size_t i = 1; i < processed_ns.size(); ++i)
    if (processed_ns[i] - processed_ns[i - 1] > silence_to - silence_from)
      silence_from = processed_ns[i - 1], silence_to = processed_ns[i];
  // The camera's 5 s gap less a frame's inference on either side: at least 3 s unless a frame
  // takes over a second, which the loop would then show as its own stall.
  ASSERT_GE(silence_to - silence_from, int64_t{3'000'000'000}) << "no silence seen in the loop's progress";
  ASSERT_LE(silence_to - silence_from, int64_t{kSilenceMs + 3000} * 1000000) << "the loop stalled beyond the camera's gap";
  std::vector<int64_t> before, during, after;
  int stalled = 0, ready = 0;
  for (const Received& r : received) {
    ready += r.text.rfind("READY=1", 0) == 0;
    if (r.text.find("stalled for") != std::string::npos && r.text.find("no frame from the camera") != std::string::npos)
      if (++stalled == 1) std::printf("%s\n", r.text.c_str());
    if (r.text.rfind("WATCHDOG=1", 0) != 0) continue;
    // The first keep-alive after the last progress is the one that reports it (it comes up to an
    // interval and a pass later); any other in the silence would be a keep-alive without progress.
    const bool reports_last_progress = r.t_ns >= silence_from && (before.empty() || before.back() < silence_from);
    (r.t_ns < silence_from || (reports_last_progress && r.t_ns < silence_to) ? before
     : r.t_ns < silence_to                                                  ? during
                                                                            : after)
        .push_back(r.t_ns);
  }
  std::printf("keep-alives: %zu while frames flow, %zu while the camera is silent, %zu after; %d stall status lines\n",
              before.size(), during.size(), after.size(), stalled);
  EXPECT_EQ(ready, 1);
  EXPECT_GE(before.size(), 3u);
  EXPECT_EQ(during.size(), 0u);
  EXPECT_GE(stalled, 2);  // at most one an interval, over 5 s
  EXPECT_GE(after.size(), 2u);
}

// Triggered and idle: the inference thread's empty trigger waits keep the keep-alives going, until
// the trigger input dies (a GPIO trigger thread ended on an error): no trigger can come any more,
// so they stop and a status line says why. The loop's passes are given by hand; the notifier and
// its socket, the handshake and its heartbeat are the real ones.
TEST(ServiceHealth, EmptyTriggerWaitsStopCountingWhenTheTriggerInputFails) {
  const auto dir = std::filesystem::temp_directory_path() / ("dfgap-health-gpio-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string socket_path = (dir / "notify").string();
  UniqueFd manager(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::snprintf(address.sun_path, sizeof address.sun_path, "%s", socket_path.c_str());
  ASSERT_EQ(::bind(manager.get(), reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  const auto drain = [&] {
    std::vector<std::string> out;
    char message[1024];
    for (ssize_t got; (got = ::recv(manager.get(), message, sizeof message, 0)) > 0;)
      out.emplace_back(message, size_t(got));
    return out;
  };
  ::setenv("NOTIFY_SOCKET", socket_path.c_str(), 1);
  ::setenv("WATCHDOG_USEC", "400000", 1);  // keep-alives every 0.2 s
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
  ::unsetenv("NOTIFY_SOCKET");
  ::unsetenv("WATCHDOG_USEC");
  std::filesystem::remove_all(dir);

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

}  // namespace
}  // namespace dfgap::edge
