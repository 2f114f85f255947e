// dfgap-edge-soak: the service's loop over many frames (issue #19: 10,000), wired as `run` wires
// it: a looping raw RGB24 replay of the shipped views through capture, conversion, the int8
// model and publishing, the Modbus TCP server on the loopback with a libmodbus client polling the
// header and the first part record every 100 ms (the PLC), the health check sending keep-alives
// to a real notify socket, and the status page with a browser's requests (status.json and
// frame.jpg every 250 ms). It prints resident memory at each sample, the heap calls of the loop's
// threads after warm-up (the page's and the clients' threads are exempt, as in
// loop_no_allocation_test.cc), and the PLC's reads asked and answered. A bench, not a timed test:
// it exits 1 when a heap call was made after warm-up, resident memory grew by more than
// --max-rss-growth-kib after it, or a PLC read went unanswered; 2 when it cannot be set up.
//
//   build/app/edge/dfgap-edge-soak [--soak-frames 10000] [--warmup 100] [--threads 1]
#include <fcntl.h>
#include <modbus.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>

#include "app/edge/clock.h"
#include "app/edge/fixture_recording.h"
#include "app/edge/loop.h"
#include "app/edge/notify_listener.h"
#include "app/edge/plc_interface.h"
#include "app/edge/service.h"
#include "app/edge/service_health.h"
#include "app/edge/service_notifier.h"
#include "app/edge/status_feed.h"
#include "app/edge/status_server.h"
#include "common/malloc_counter.h"
#include "common/unique_fd.h"
#include "hal/camera/replay_source.h"

// Last: it brings in <resolv.h>, whose _res macro breaks Eigen's headers included after it.
#include <httplib.h>

namespace dfgap::edge {
namespace {

// The process's resident memory (/proc/self/statm's second field, in pages), read without a heap
// call: it is sampled on the publishing thread while heap calls are counted. -1: unreadable.
long resident_kib() {
  UniqueFd fd(::open("/proc/self/statm", O_RDONLY | O_CLOEXEC));
  if (!fd) return -1;
  char text[128];
  const ssize_t n = ::read(fd.get(), text, sizeof text - 1);
  if (n <= 0) return -1;
  text[n] = 0;
  char* end = nullptr;
  std::strtol(text, &end, 10);  // the total size
  const long resident_pages = std::strtol(end, nullptr, 10);
  return resident_pages * (::sysconf(_SC_PAGESIZE) / 1024);
}

// Counts the keep-alives that reach the notify socket, on a thread of its own that allocates nothing.
class KeepaliveCounter {
 public:
  explicit KeepaliveCounter(const NotifyListener& listener)
      : reader_([this, &listener] {
          char message[1024];
          while (reading_) keepalives_ += listener.receive(message).starts_with("WATCHDOG=1\n");
        }) {}
  ~KeepaliveCounter() {
    reading_ = false;
    reader_.join();
  }
  int keepalives() const { return keepalives_; }

 private:
  std::atomic<bool> reading_{true};
  std::atomic<int> keepalives_{0};
  std::thread reader_;
};

struct SoakArgs {
  int frames = 10000, warmup = 100, threads = 1, sample_every = 500;
  long max_rss_growth_kib = 1024;
  std::filesystem::path model, source_dir = ".";
};

int setup_error(const std::string& message) {
  std::fprintf(stderr, "soak: %s\n", message.c_str());
  return 2;
}

int soak(const SoakArgs& args) {
  cv::setNumThreads(0);
  if (Status s = setup_logging("warn"); !s) return setup_error(s.error().message);
  const auto work = std::filesystem::temp_directory_path() / ("dfgap-edge-soak-" + std::to_string(::getpid()));
  std::error_code ec;
  std::filesystem::create_directories(work, ec);
  if (ec) return setup_error(work.string() + ": " + ec.message());
  auto recording = write_fixture_recording(args.source_dir, work / "recording", 33333);
  if (!recording) return setup_error(recording.error().message);
  const int width = recording->width, height = recording->height;

  EdgeConfig config = default_config();
  config.model.path = args.model.empty() ? args.source_dir / "model/weights/dfgap-edge-int8.dfgap" : args.model;
  config.model.score_threshold = 0.01;  // every part mask and pose: the arena's worst case
  config.model.threads = args.threads;
  config.log.stats_interval_s = 0;
  config.modbus.tcp.bind_address = "127.0.0.1";
  config.modbus.tcp.port = 0;
  auto plc = start_plc_interface(config);
  if (!plc) return setup_error(plc.error().message);
  plc::PlcHandshake& hs = *(*plc)->handshake;
  hs.set_online(true);

  camera::ReplayConfig rc;
  rc.path = recording->dir;
  rc.loop = true;
  auto source = camera::ReplaySource::open(rc);
  if (!source) return setup_error(source.error().message);
  // The shipped fixture's camera (tests/fixtures/tiny/*/metafile).
  const std::array<double, 4> k{507.455168378114, 507.455168378114, (width - 1) / 2.0, (height - 1) / 2.0};
  auto perception = Perception::create(perception_options(config, width, height, k));
  if (!perception) return setup_error(perception.error().message);
  auto converter = camera::RgbConverter::create();
  if (!converter) return setup_error(converter.error().message);
  Publisher publisher(hs, config.grasp, base_from_camera(config), monotonic_ns());

  const std::string socket_path = (work / "notify").string();
  auto listener = NotifyListener::bind(socket_path, "2000000");  // keep-alives every second
  if (!listener) return setup_error(listener.error().message);
  const KeepaliveCounter manager(**listener);
  const ServiceNotifier notifier;
  std::atomic<bool> stop{false};
  ServiceHealth health(notifier, hs, HealthOptions{.heartbeat_ms = config.modbus.handshake.heartbeat_ms}, stop);

  StatusFeed feed(width, height, config.model.max_parts);
  StatusPageConfig page_config;
  page_config.enabled = true;
  page_config.port = 0;
  StatusSources sources;
  sources.feed = &feed;
  sources.plc = &hs;
  sources.tcp = (*plc)->tcp.get();
  sources.keepalives = [&health] { return health.keepalives(); };
  sources.mode = "soak";
  sources.intrinsics = k;
  auto page = StatusServer::start(page_config, sources, [] { malloc_counter::exempt = true; });
  if (!page) return setup_error(page.error().message);

  std::atomic<bool> clients_run{true};
  std::atomic<long> plc_reads{0}, plc_answered{0}, page_requests{0}, page_answered{0};
  std::thread plc_client([&, port = (*plc)->tcp->port()] {
    malloc_counter::exempt = true;
    modbus_t* ctx = modbus_new_tcp("127.0.0.1", port);
    if (!ctx || modbus_connect(ctx) != 0) {
      std::fprintf(stderr, "soak: the PLC client cannot connect to port %u\n", port);
      if (ctx) modbus_free(ctx);
      return;
    }
    uint16_t header[40], record[104];  // docs/modbus.md: the header block, part record 0 (int32 array)
    while (clients_run) {
      plc_reads += 2;
      plc_answered += modbus_read_registers(ctx, 0, 40, header) == 40;
      plc_answered += modbus_read_registers(ctx, 1000, 104, record) == 104;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    modbus_close(ctx);
    modbus_free(ctx);
  });
  std::thread browser([&, port = (*page)->port()] {
    malloc_counter::exempt = true;
    httplib::Client client("127.0.0.1", port);
    while (clients_run) {
      for (const char* path : {"/status.json", "/frame.jpg"}) {
        ++page_requests;
        if (auto res = client.Get(path); res && res->status == 200) ++page_answered;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
  });

  LoopOptions lo = loop_options(config);
  lo.every_frame = true;
  lo.recorded_timestamps = true;
  // Samples of resident memory: the warm-up's end, then every sample_every frames (preallocated).
  std::vector<long> rss(size_t(args.frames / args.sample_every + 2), 0);
  std::atomic<int> frames{0}, samples{0};
  std::atomic<uint64_t> parts{0};
  const int64_t t_start = monotonic_ns();
  std::atomic<int64_t> t_warm{0};
  EdgeLoop loop(lo, **source, **converter, **perception, publisher, hs, nullptr, [&](const FrameResult& r) {
    feed.on_frame(r, publisher.last(), monotonic_ns());
    const int n = ++frames;
    if (n > args.warmup) parts += uint64_t(r.count);
    const bool sample = n == args.warmup || (n > args.warmup && (n - args.warmup) % args.sample_every == 0) ||
                        n == args.warmup + args.frames;
    if (sample && size_t(samples) < rss.size()) rss[size_t(samples++)] = resident_kib();  // a read(2), no heap
    if (n == args.warmup) {
      t_warm = monotonic_ns();
      malloc_counter::allocations = 0;
      malloc_counter::counting = true;
    } else if (n == args.warmup + args.frames) {
      malloc_counter::counting = false;
      stop = true;
    }
  });
  loop.set_pass_hook([&](const LoopProgress& p) {
    health.on_pass(p, monotonic_ns());
    feed.on_pass(p);
  });
  std::printf("soak: %d frames after %d of warm-up, %dx%d replay, %s, %d thread(s); the PLC and a browser polling\n",
              args.frames, args.warmup, width, height, config.model.path.filename().c_str(), args.threads);
  std::fflush(stdout);
  const Status ran = loop.run(stop);
  malloc_counter::counting = false;
  const long heap_calls = malloc_counter::allocations.load();
  const int64_t t_end = monotonic_ns();
  clients_run = false;
  plc_client.join();
  browser.join();
  page->reset();
  if (!ran) return setup_error("the loop ended: " + ran.error().message);
  const int counted = frames - args.warmup;
  if (counted < args.frames) {
    std::printf("soak: FAILED: the loop stopped after %d frames\n", counted);
    return 1;
  }

  const int n = samples;
  long largest = 0;
  std::printf("soak: resident memory (KiB) at frame");
  for (int i = 0; i < n; ++i) {
    const int at = i == 0 ? args.warmup : std::min(args.warmup + i * args.sample_every, args.warmup + args.frames);
    std::printf(" %d: %ld%s", at, rss[size_t(i)], i + 1 < n ? "," : "\n");
    largest = std::max(largest, rss[size_t(i)]);
  }
  const long growth = largest - rss[0];
  const double counted_s = double(t_end - t_warm) / 1e9;
  std::printf("soak: %d frames in %.1f s after warm-up (%.1f ms a frame; %.1f s in all), %llu parts\n", counted,
              counted_s, 1000.0 * counted_s / counted, double(t_end - t_start) / 1e9,
              static_cast<unsigned long long>(parts.load()));
  std::printf("soak: heap calls on the loop's threads after warm-up: %ld\n", heap_calls);
  std::printf("soak: resident memory growth after warm-up: %ld KiB (largest sample minus the first; limit %ld)\n",
              growth, args.max_rss_growth_kib);
  std::printf("soak: PLC reads answered %ld of %ld; page requests answered %ld of %ld; %d keep-alives\n",
              plc_answered.load(), plc_reads.load(), page_answered.load(), page_requests.load(),
              manager.keepalives());
  std::filesystem::remove_all(work);
  const bool ok = heap_calls == 0 && growth <= args.max_rss_growth_kib && plc_reads > 0 &&
                  plc_answered == plc_reads && page_answered > 0 && manager.keepalives() > 0;
  std::printf("soak: %s\n", ok ? "passed" : "FAILED");
  return ok ? 0 : 1;
}

}  // namespace
}  // namespace dfgap::edge

int main(int argc, char** argv) {
  dfgap::edge::SoakArgs args;
  CLI::App app{"The service's loop over many frames: heap calls, resident memory, the PLC's reads"};
  app.add_option("--soak-frames", args.frames, "Frames counted after warm-up")->check(CLI::Range(1, 10'000'000));
  app.add_option("--warmup", args.warmup, "Frames before counting")->check(CLI::Range(1, 100'000));
  app.add_option("--threads", args.threads, "The model's threads")->check(CLI::Range(1, 64));
  app.add_option("--sample-every", args.sample_every, "Frames between resident-memory samples")->check(CLI::Range(1, 1'000'000));
  app.add_option("--max-rss-growth-kib", args.max_rss_growth_kib, "Resident memory growth allowed after warm-up");
  app.add_option("--model", args.model, "Model file (default: the shipped int8 one)");
  app.add_option("--source-dir", args.source_dir, "The checkout (the shipped views and model)");
  CLI11_PARSE(app, argc, argv);
  if (!dfgap::malloc_counter::kAvailable) {
    std::fprintf(stderr, "soak: malloc belongs to a sanitizer in this build; heap calls cannot be counted\n");
    return 2;
  }
  return dfgap::edge::soak(args);
}
