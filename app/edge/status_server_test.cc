// The status page's parts: the feed's hand-off (no heap call, counters over several loops), the
// histograms' buckets, the Prometheus text, and the server itself through a real HTTP client:
// the page, its JSON, its JPEG (decoded by libjpeg-turbo), /metrics, refused methods and a
// port already taken. The page in a browser against a running replay: tests/edge/test_status_page.py.
#include <sys/socket.h>

#include <chrono>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <turbojpeg.h>

#include "app/edge/prometheus_text.h"
#include "app/edge/stage_histograms.h"
#include "app/edge/status_feed.h"
#include "app/edge/status_server.h"
#include "common/malloc_counter.h"

// Last: it brings in <resolv.h>, whose _res macro breaks Eigen's headers included after it.
#include <httplib.h>

namespace dfgap::edge {
namespace {

FrameResult test_frame(int parts) {
  FrameResult r = make_frame_result(320, 240, 16);
  r.sequence = 41;
  r.count = parts;
  for (size_t i = 0; i < r.rgb.size(); ++i) r.rgb[i] = uint8_t(i % 251);
  for (int p = 0; p < parts; ++p) {
    PartResult& part = r.parts[size_t(p)];
    part.part_class = p % 9;
    part.score = 0.9f - 0.1f * float(p);
    part.has_pose = true;
    part.rotation = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    part.translation = {0.01f * float(p), 0, 0.5f};
    part.sigma_rotation_deg = 12.5f;
    uint8_t* m = r.masks.data() + size_t(p) * 320 * 240;
    for (int y = 20 * p; y < 20 * p + 15; ++y)
      for (int x = 30; x < 90; ++x) m[y * 320 + x] = 255;
  }
  r.times.segmentation = 120'000'000;
  r.times.pose = 80'000'000;
  return r;
}

TEST(StatusFeed, HandsTheFrameOffWithoutAHeapCall) {
  if (!malloc_counter::kAvailable) GTEST_SKIP() << "malloc is the sanitizer's here";
  StatusFeed feed(320, 240, 16);
  const FrameResult r = test_frame(3);
  plc::ResultSnapshot published;
  published.count = 3;
  published.parts[1].has_grasp = true;
  published.parts[1].camera.grasp = {0.1, 0.2, 0.3};
  LoopProgress p;
  p.published = 1;
  p.parts = 3;
  EXPECT_EQ(malloc_counter::allocations_in([&] {
              for (int i = 0; i < 5; ++i) {
                feed.on_frame(r, published, 1'000'000'000 + i);
                feed.on_pass(p);
              }
            }),
            0);
  const StatusFrame* f = feed.take_frame();
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->ordinal, 5u);
  EXPECT_EQ(f->frame.count, 3);
  EXPECT_EQ(f->frame.sequence, 41u);
  EXPECT_EQ(f->frame.rgb, r.rgb);
  EXPECT_TRUE(std::equal(r.masks.begin(), r.masks.begin() + 3 * 320 * 240, f->frame.masks.begin()));
  EXPECT_EQ(f->result.parts[1].camera.grasp[2], 0.3);
  EXPECT_EQ(feed.take_frame(), nullptr);  // nothing newer
}

TEST(StatusFeed, CountersAddUpOverLoops) {
  StatusFeed feed(16, 16, 1);
  LoopProgress p;
  p.published = 4;
  p.parts = 10;
  p.dropped = 1;
  feed.on_pass(p);
  feed.next_loop();
  EXPECT_EQ(feed.counters().published, 4u);
  p.published = 2;
  p.parts = 3;
  p.dropped = 0;
  p.camera_lost = true;
  feed.on_pass(p);
  const StatusCounters c = feed.counters();
  EXPECT_EQ(c.published, 6u);
  EXPECT_EQ(c.parts, 13u);
  EXPECT_EQ(c.dropped, 1u);
  EXPECT_TRUE(c.camera_lost);
}

TEST(StatusFeed, AFrameLargerThanTheBuffersIsCutNotReallocated) {
  FrameResult small = make_frame_result(320, 240, 2);
  const FrameResult r = test_frame(5);
  copy_frame(r, small);
  EXPECT_EQ(small.count, 2);
  EXPECT_EQ(small.masks.size(), size_t(2) * 320 * 240);
}

TEST(StageHistograms, ValuesOnABoundGoIntoItsBucket) {
  StageHistograms h;
  StageTimes t;
  t.capture = 1'000'000;        // exactly 0.001 s
  t.segmentation = 1'000'001;   // just above
  t.pose = 20'000'000'000;      // above every bound
  h.observe(t, 500'000'000);
  const auto r = h.read();
  const auto bucket_of = [](double s) {
    return size_t(std::find(kLatencyBucketsS.begin(), kLatencyBucketsS.end(), s) - kLatencyBucketsS.begin());
  };
  EXPECT_EQ(r[size_t(TimedStage::kCapture)].buckets[bucket_of(0.001)], 1u);
  EXPECT_EQ(r[size_t(TimedStage::kSegmentation)].buckets[bucket_of(0.0025)], 1u);
  EXPECT_EQ(r[size_t(TimedStage::kPose)].buckets.back(), 1u);
  EXPECT_EQ(r[size_t(TimedStage::kFrame)].buckets[bucket_of(0.5)], 1u);
  EXPECT_EQ(r[size_t(TimedStage::kFrame)].count, 1u);
  EXPECT_DOUBLE_EQ(r[size_t(TimedStage::kPose)].sum_s, 20.0);
}

TEST(PrometheusText, CumulativeBucketsAndEscapedLabels) {
  StatusReport r;
  r.mode = "run";
  r.camera = "replay:a \"b\"\\c\nd";
  r.histograms[size_t(TimedStage::kFrame)].buckets[3] = 2;
  r.histograms[size_t(TimedStage::kFrame)].buckets[5] = 1;
  r.histograms[size_t(TimedStage::kFrame)].count = 3;
  r.tcp = true;
  r.tcp_stats.requests = 7;
  r.camera_state = CameraState::kLost;
  const std::string text = prometheus_text(r);
  EXPECT_NE(text.find("dfgap_edge_info{mode=\"run\",camera=\"replay:a \\\"b\\\"\\\\c\\nd\"} 1\n"), std::string::npos) << text;
  EXPECT_NE(text.find("dfgap_edge_frame_latency_seconds_bucket{le=\"0.001\"} 2\n"), std::string::npos) << text;
  EXPECT_NE(text.find("dfgap_edge_frame_latency_seconds_bucket{le=\"0.005\"} 3\n"), std::string::npos) << text;
  EXPECT_NE(text.find("dfgap_edge_frame_latency_seconds_bucket{le=\"+Inf\"} 3\n"), std::string::npos) << text;
  EXPECT_NE(text.find("dfgap_edge_frame_latency_seconds_count 3\n"), std::string::npos) << text;
  EXPECT_NE(text.find("dfgap_edge_modbus_requests_total{transport=\"tcp\"} 7\n"), std::string::npos) << text;
  EXPECT_EQ(text.find("transport=\"rtu\""), std::string::npos) << "no RTU server: no RTU samples";
  EXPECT_NE(text.find("dfgap_edge_camera_state{state=\"lost\"} 1\n"), std::string::npos) << text;
  EXPECT_NE(text.find("dfgap_edge_camera_state{state=\"streaming\"} 0\n"), std::string::npos) << text;
  EXPECT_NE(text.find("# TYPE dfgap_edge_stage_duration_seconds histogram\n"), std::string::npos);
  EXPECT_NE(text.find("dfgap_edge_stage_duration_seconds_bucket{stage=\"segmentation\",le=\"0.0001\"} 0\n"),
            std::string::npos) << text;
}

class StatusServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    StatusPageConfig c;
    c.enabled = true;
    c.port = 0;
    StatusSources s;
    s.feed = &feed;
    s.mode = "test";
    s.camera = "replay:test";
    s.intrinsics = std::array<double, 4>{300, 300, 159.5, 119.5};
    auto started = StatusServer::start(c, s);
    ASSERT_TRUE(started.ok()) << started.error().message;
    server = std::move(*started);
  }
  // /status.json once the renderer has the frame with this ordinal.
  nlohmann::json status_with_frame(httplib::Client& client, uint64_t id) {
    for (int i = 0; i < 200; ++i) {
      auto res = client.Get("/status.json");
      if (res && res->status == 200) {
        nlohmann::json j = nlohmann::json::parse(res->body);
        if (!j["frame"].is_null() && j["frame"]["id"] == id) return j;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(25));
    }
    ADD_FAILURE() << "no frame " << id << " on the page";
    return {};
  }
  StatusFeed feed{320, 240, 16};
  std::unique_ptr<StatusServer> server;
};

TEST_F(StatusServerTest, ServesThePageItsStatusAndTheDrawnFrame) {
  httplib::Client client("127.0.0.1", server->port());
  auto page = client.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("<title>DFGAP Edge status</title>"), std::string::npos);
  auto none = client.Get("/frame.jpg");
  ASSERT_TRUE(none);
  EXPECT_EQ(none->status, 404);

  plc::ResultSnapshot published;
  published.count = 2;
  published.parts[0].has_grasp = true;
  published.parts[0].camera.grasp = {0.1, 0.2, 0.3};
  feed.on_frame(test_frame(2), published, 5'000'000'000);
  const nlohmann::json j = status_with_frame(client, 1);
  ASSERT_TRUE(j.contains("frame"));
  EXPECT_EQ(j["mode"], "test");
  EXPECT_EQ(j["frame"]["sequence"], 41);
  ASSERT_EQ(j["frame"]["parts"].size(), 2u);
  EXPECT_EQ(j["frame"]["parts"][0]["class"], "line_fixed_handle");
  EXPECT_EQ(j["frame"]["parts"][0]["camera"]["grasp"], nlohmann::json({0.1, 0.2, 0.3}));
  EXPECT_NEAR(j["frame"]["parts"][1]["sigma_rotation_deg"].get<double>(), 12.5, 1e-6);
  EXPECT_NEAR(j["frame"]["stages_ms"]["segmentation"].get<double>(), 120.0, 1e-9);

  auto jpeg = client.Get("/frame.jpg");
  ASSERT_TRUE(jpeg);
  EXPECT_EQ(jpeg->status, 200);
  EXPECT_EQ(jpeg->get_header_value("Content-Type"), "image/jpeg");
  tjhandle d = tjInitDecompress();
  int w = 0, h = 0, sub = 0, colorspace = 0;
  ASSERT_EQ(tjDecompressHeader3(d, reinterpret_cast<const unsigned char*>(jpeg->body.data()),
                                static_cast<unsigned long>(jpeg->body.size()), &w, &h, &sub, &colorspace),
            0);
  std::vector<uint8_t> rgb(size_t(w) * size_t(h) * 3);
  ASSERT_EQ(tjDecompress2(d, reinterpret_cast<const unsigned char*>(jpeg->body.data()),
                          static_cast<unsigned long>(jpeg->body.size()), rgb.data(), w, 0, h, TJPF_RGB, 0),
            0);
  tjDestroy(d);
  EXPECT_EQ(w, 640);  // 320 x 240 scaled by 2 for legible labels
  EXPECT_EQ(h, 480);
  // Inside part 1's mask (rows 0-14, columns 30-89 at 320x240) the class colour is blended in:
  // the image there is not the plain gradient any more.
  const auto at = [&](int x, int y, int c) { return int(rgb[(size_t(y) * size_t(w) + size_t(x)) * 3 + size_t(c)]); };
  const FrameResult plain = test_frame(0);
  const auto src = [&](int x, int y, int c) { return int(plain.rgb[(size_t(y) * 320 + size_t(x)) * 3 + size_t(c)]); };
  int changed = 0;
  for (int x = 70; x < 170; x += 10) changed += std::abs(at(x, 12, 0) - src(x / 2, 6, 0)) > 30;
  EXPECT_GE(changed, 5);

  auto metrics = client.Get("/metrics");
  ASSERT_TRUE(metrics);
  EXPECT_EQ(metrics->status, 200);
  EXPECT_EQ(metrics->get_header_value("Content-Type"), "text/plain; version=0.0.4; charset=utf-8");
  EXPECT_NE(metrics->body.find("dfgap_edge_stage_duration_seconds_bucket{stage=\"segmentation\",le=\"0.25\"} 1\n"),
            std::string::npos) << metrics->body;
}

TEST_F(StatusServerTest, IsReadOnly) {
  httplib::Client client("127.0.0.1", server->port());
  const auto refused = [](const httplib::Result& res) {
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 405);
    EXPECT_EQ(res->get_header_value("Allow"), "GET, HEAD");
  };
  refused(client.Post("/", "x", "text/plain"));
  refused(client.Put("/status.json", "{}", "application/json"));
  refused(client.Delete("/metrics"));
}

TEST_F(StatusServerTest, APortInUseIsAnErrorNamingIt) {
  StatusPageConfig c;
  c.enabled = true;
  c.port = server->port();
  StatusSources s;
  s.feed = &feed;
  auto second = StatusServer::start(c, s);
  ASSERT_FALSE(second.ok());
  EXPECT_NE(second.error().message.find("127.0.0.1:" + std::to_string(server->port())), std::string::npos)
      << second.error().message;
}

}  // namespace
}  // namespace dfgap::edge
