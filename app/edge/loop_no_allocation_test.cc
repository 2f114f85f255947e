// The whole frame loop allocates nothing per frame after warm-up: a raw RGB24 recording of the
// shipped views replayed (looping) through capture, RGB conversion, preprocessing, both graphs
// (segmentation and pose, XNNPACK), the grasp targets and the register snapshot, on the loop's
// three threads. PNG frames are not used: OpenCV's decoder allocates per image. Counted with
// common/malloc_counter.h over every thread, from the end of a warm-up frame to the end of
// kCounted further frames. The service's health check runs on every pass too, sending its
// keep-alives and status lines to a real notify socket, and the status page is attached: its
// feed takes every frame on the publishing thread while a client polls the page's frame and
// status over HTTP. The page's own threads (and the client's) allocate, by design, and are
// marked exempt; the loop's three threads must still make no heap call.
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <string_view>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "app/edge/clock.h"
#include "app/edge/fixture_recording.h"
#include "app/edge/loop.h"
#include "app/edge/notify_listener.h"
#include "app/edge/service.h"
#include "app/edge/service_health.h"
#include "app/edge/service_notifier.h"
#include "app/edge/status_feed.h"
#include "app/edge/status_server.h"
#include "common/malloc_counter.h"
#include "hal/camera/replay_source.h"

// Last: it brings in <resolv.h>, whose _res macro breaks Eigen's headers included after it.
#include <httplib.h>

namespace dfgap::edge {
namespace {

constexpr int kWarmup = 2, kCounted = 6;

std::filesystem::path source_dir() {
  const char* d = std::getenv("DFGAP_SOURCE_DIR");
  return d ? d : ".";
}

// The fixture's four views as RGB24 frames.
std::filesystem::path raw_recording() {
  const auto dir = std::filesystem::temp_directory_path() / ("dfgap-edge-raw-" + std::to_string(::getpid()));
  auto written = write_fixture_recording(source_dir(), dir, 33000);
  EXPECT_TRUE(written.ok()) << written.error().message;
  return dir;
}

TEST(EdgeLoopNoAllocation, WholeLoopOverFramesAfterWarmup) {
  if (!malloc_counter::kAvailable) GTEST_SKIP() << "malloc is the sanitizer's here";
  cv::setNumThreads(0);
  ASSERT_TRUE(setup_logging("warn").ok());
  const auto dir = raw_recording();
  camera::ReplayConfig rc;
  rc.path = dir;
  rc.loop = true;
  auto src = camera::ReplaySource::open(rc);
  ASSERT_TRUE(src.ok()) << src.error().message;

  EdgeConfig config = default_config();
  config.model.path = source_dir() / "model/weights/dfgap-edge-int8.dfgap";
  config.model.score_threshold = 0.01;  // every part mask and pose computed (the shipped model scores below 0.05)
  config.model.threads = 2;
  config.log.stats_interval_s = 0;
  const std::array<double, 4> k{507.455168378114, 507.455168378114, 159.5, 159.5};
  auto perception = Perception::create(perception_options(config, 320, 320, k));
  ASSERT_TRUE(perception.ok()) << perception.error().message;
  ASSERT_TRUE((*perception)->has_pose());
  auto plc = plc::PlcHandshake::create(config.modbus.map, config.modbus.handshake);
  ASSERT_TRUE(plc.ok());
  (*plc)->set_online(true);
  auto converter = camera::RgbConverter::create();
  ASSERT_TRUE(converter.ok());
  Publisher publisher(**plc, config.grasp, base_from_camera(config), 0);

  // A notify socket as systemd gives one, keep-alives every 100 ms (WATCHDOG_USEC is twice that).
  const std::string socket_path = (dir.parent_path() / ("dfgap-notify-" + std::to_string(::getpid()))).string();
  auto manager = NotifyListener::bind(socket_path, "200000");
  ASSERT_TRUE(manager.ok()) << manager.error().message;
  const ServiceNotifier notifier;
  ASSERT_EQ(notifier.keepalive_interval_ns(), 100'000'000);

  LoopOptions lo = loop_options(config);
  lo.every_frame = true;
  lo.recorded_timestamps = true;
  std::atomic<bool> stop{false};
  ServiceHealth health(notifier, **plc, HealthOptions{}, stop);
  // Read as the manager does: a datagram queue holds few messages and a full one blocks senders.
  // Its own thread allocates nothing while counting either (a fixed buffer, plain counters).
  std::atomic<int> ready{0}, keepalives{0};
  std::atomic<bool> reading{true};
  std::thread reader([&] {
    char buffer[1024];
    while (reading) {
      const std::string_view message = (*manager)->receive(buffer);
      ready += message.starts_with("READY=1\n");
      keepalives += message.starts_with("WATCHDOG=1\n");
    }
  });
  StatusFeed feed(320, 320, config.model.max_parts);
  StatusPageConfig page_config;
  page_config.enabled = true;
  page_config.port = 0;
  StatusSources sources;
  sources.feed = &feed;
  sources.plc = plc->get();
  sources.keepalives = [&health] { return health.keepalives(); };
  sources.mode = "test";
  sources.intrinsics = k;
  // Without the exemption the page's threads make millions of heap calls here: the count sees them.
  auto page = StatusServer::start(page_config, sources, [] { malloc_counter::exempt = true; });
  ASSERT_TRUE(page.ok()) << page.error().message;
  // A browser's requests: the page's status and its newest frame, every 20 ms.
  std::atomic<bool> polling{true};
  std::atomic<int> jpegs{0}, statuses{0};
  std::thread browser([&, port = (*page)->port()] {
    malloc_counter::exempt = true;
    httplib::Client client("127.0.0.1", port);
    while (polling) {
      if (auto res = client.Get("/status.json"); res && res->status == 200) ++statuses;
      if (auto res = client.Get("/frame.jpg"); res && res->status == 200 && res->body.size() > 2 &&
                                               uint8_t(res->body[0]) == 0xFF && uint8_t(res->body[1]) == 0xD8)
        ++jpegs;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));  // 25 times the page's own rate
    }
  });
  std::atomic<int> jpegs_at_start{0}, jpegs_at_end{0};

  std::atomic<uint64_t> keepalives_at_start{0}, keepalives_at_end{0};
  std::atomic<int> frames{0}, parts{0}, posed{0};
  EdgeLoop loop(lo, **src, **converter, **perception, publisher, **plc, nullptr, [&](const FrameResult& r) {
    feed.on_frame(r, publisher.last(), monotonic_ns());
    const int n = ++frames;
    if (n == kWarmup) {
      keepalives_at_start = health.keepalives();
      jpegs_at_start = jpegs.load();
      malloc_counter::allocations = 0;
      malloc_counter::counting = true;
    } else if (n == kWarmup + kCounted) {
      malloc_counter::counting = false;
      keepalives_at_end = health.keepalives();
      jpegs_at_end = jpegs.load();
      stop = true;
    }
    if (n > kWarmup && n <= kWarmup + kCounted) {
      parts += r.count;
      for (int i = 0; i < r.count; ++i) posed += r.parts[size_t(i)].has_pose;
    }
  });
  loop.set_pass_hook([&](const LoopProgress& p) {
    health.on_pass(p, monotonic_ns());
    feed.on_pass(p);
  });
  ASSERT_TRUE(loop.run(stop).ok());
  malloc_counter::counting = false;
  polling = false;
  browser.join();
  page->reset();
  EXPECT_GE(jpegs_at_end - jpegs_at_start, 2) << "the page's frames fetched while counting";
  EXPECT_GT(statuses.load(), 0);
  EXPECT_EQ(feed.counters().published, uint64_t(frames.load()));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the last datagrams
  reading = false;
  reader.join();
  manager->reset();  // NOTIFY_SOCKET unset, the socket removed
  EXPECT_EQ(ready, 1);
  EXPECT_GE(keepalives_at_end - keepalives_at_start, uint64_t{kCounted} / 2) << "keep-alives in the counted frames";
  EXPECT_EQ(uint64_t(keepalives.load()), health.keepalives());
  const long n = malloc_counter::allocations.load();
  // The frame already in the model when stop came is finished and published too.
  EXPECT_GE(frames.load(), kWarmup + kCounted);
  EXPECT_LE(frames.load(), kWarmup + kCounted + 1);
  EXPECT_EQ(parts.load(), 16 * kCounted);  // 16 part masks a view at 0.01
  EXPECT_EQ(posed.load(), 16 * kCounted);
  EXPECT_EQ(n, 0) << n << " heap calls over " << kCounted << " frames";
  std::filesystem::remove_all(dir);
}

// The hook sees the loop's set-up: the count above is not zero by construction.
TEST(EdgeLoopNoAllocation, InterpositionCounts) {
  if (!malloc_counter::kAvailable) GTEST_SKIP() << "malloc is the sanitizer's here";
  EXPECT_GT(malloc_counter::allocations_in([] { SlotPipeline p(3, true); std::vector<FrameResult> v(2); }), 0);
}

}  // namespace
}  // namespace dfgap::edge
