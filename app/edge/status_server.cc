#include "app/edge/status_server.h"

#include <atomic>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>

#include "app/edge/clock.h"
#include "app/edge/prometheus_text.h"
#include "app/edge/status_page_html.h"
#include "app/edge/status_render.h"
#include "app/edge/status_report.h"

// Last: it brings in <resolv.h>, whose _res macro breaks Eigen's headers included after it.
#include <httplib.h>

namespace dfgap::edge {
namespace {

// httplib's request workers, with thread_init run on each before it takes work.
class WorkerPool : public httplib::TaskQueue {
 public:
  WorkerPool(size_t n, const std::function<void()>& init) {
    for (size_t i = 0; i < n; ++i)
      threads_.emplace_back([this, init] {
        if (init) init();
        work();
      });
  }
  void enqueue(std::function<void()> fn) override {
    {
      const std::lock_guard lock(mutex_);
      jobs_.push_back(std::move(fn));
    }
    cv_.notify_one();
  }
  void shutdown() override {
    {
      const std::lock_guard lock(mutex_);
      stopping_ = true;
    }
    cv_.notify_all();
    for (auto& t : threads_) t.join();
  }

 private:
  void work() {
    for (;;) {
      std::function<void()> job;
      {
        std::unique_lock lock(mutex_);
        cv_.wait(lock, [&] { return stopping_ || !jobs_.empty(); });
        if (jobs_.empty()) return;
        job = std::move(jobs_.front());
        jobs_.pop_front();
      }
      job();
    }
  }
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> jobs_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

constexpr size_t kWorkers = 8;  // a browser opens up to 6 connections, each holding a worker while kept alive
constexpr int64_t kRateWindowNs = 10'000'000'000;

}  // namespace

struct StatusServer::Impl {
  StatusPageConfig config;
  StatusSources sources;
  std::function<void()> thread_init;
  FrameRenderer renderer;
  httplib::Server http;
  uint16_t port = 0;
  int64_t t_start = monotonic_ns();

  std::mutex mutex;  // guards what the renderer hands to the request workers
  std::condition_variable wake;
  bool stopping = false;
  std::vector<uint8_t> jpeg;
  ShownFrame shown;
  double fps = 0;

  std::thread renderer_thread, listener;
  std::atomic<bool> listener_done{false};

  Impl(const StatusPageConfig& c, StatusSources s, std::function<void()> init, FrameRenderer r)
      : config(c), sources(std::move(s)), thread_init(std::move(init)), renderer(std::move(r)) {}

  void render_loop() {
    if (thread_init) thread_init();
    std::deque<std::pair<int64_t, uint64_t>> samples;  // (time, frames published): the rate's window
    std::vector<uint8_t> next;
    std::unique_lock lock(mutex);
    while (!stopping) {
      lock.unlock();
      const int64_t now = monotonic_ns();
      samples.emplace_back(now, sources.feed->counters().published);
      while (samples.size() > 2 && now - samples.front().first > kRateWindowNs) samples.pop_front();
      const double span = double(samples.back().first - samples.front().first) / 1e9;
      const double rate = span > 0.5 ? double(samples.back().second - samples.front().second) / span : 0;
      const StatusFrame* f = sources.feed->take_frame();
      ShownFrame meta;
      bool rendered = false;
      if (f) {
        const FrameResult& r = f->frame;
        meta.id = f->ordinal;
        meta.sequence = r.sequence;
        meta.width = r.width;
        meta.height = r.height;
        meta.trigger_id = r.trigger_id;
        meta.t_capture_unix_ms = r.t_capture_unix_ms;
        meta.latency_ms = double(f->latency_ns) / 1e6;
        meta.times = r.times;
        meta.count = r.count;
        meta.parts = r.parts;
        meta.records = f->result.parts;
        rendered = renderer.render(r, next).ok();
      }
      lock.lock();
      fps = rate;
      if (f) {
        shown = meta;
        if (rendered) jpeg.swap(next);
      }
      wake.wait_for(lock, std::chrono::milliseconds(50), [&] { return stopping; });
    }
  }

  StatusReport report() {
    StatusReport r;
    r.mode = sources.mode;
    r.camera = sources.camera;
    r.model = sources.model;
    r.uptime_s = double(monotonic_ns() - t_start) / 1e9;
    r.counters = sources.feed->counters();
    r.histograms = sources.feed->histograms();
    r.camera_state = r.counters.ended         ? CameraState::kEnded
                     : r.counters.camera_lost ? CameraState::kLost
                     : r.counters.captured    ? CameraState::kStreaming
                                              : CameraState::kWaiting;
    if (sources.plc) {
      const plc::StatusView v = sources.plc->status();
      r.plc_status = v.status;
      r.plc_error = v.error_code;
    }
    r.watchdog = bool(sources.keepalives);
    r.keepalives = sources.keepalives ? sources.keepalives() : 0;
    if (sources.tcp) {
      r.tcp = true;
      r.tcp_port = sources.tcp->port();
      r.tcp_stats = sources.tcp->stats();
    }
    if (sources.rtu) {
      r.rtu = true;
      r.rtu_device = sources.rtu_device;
      r.rtu_stats = sources.rtu->stats();
    }
    if (sources.log) {
      r.log = sources.log->lines();
      r.log_total = sources.log->total();
    }
    const std::lock_guard lock(mutex);
    r.frames_per_second = fps;
    r.frame = shown;
    return r;
  }

  void routes() {
    http.set_default_headers({{"Cache-Control", "no-store"}, {"X-Content-Type-Options", "nosniff"}});
    http.Get("/", [](const httplib::Request&, httplib::Response& res) {
      res.set_content(std::string(status_page_html()), "text/html; charset=utf-8");
    });
    http.Get("/status.json", [this](const httplib::Request&, httplib::Response& res) {
      res.set_content(status_json(report()).dump(), "application/json");
    });
    http.Get("/metrics", [this](const httplib::Request&, httplib::Response& res) {
      res.set_content(prometheus_text(report()), "text/plain; version=0.0.4; charset=utf-8");
    });
    http.Get("/frame.jpg", [this](const httplib::Request&, httplib::Response& res) {
      std::string body;
      {
        const std::lock_guard lock(mutex);
        body.assign(jpeg.begin(), jpeg.end());
      }
      if (body.empty()) {
        res.status = 404;
        res.set_content("no frame yet\n", "text/plain");
        return;
      }
      res.set_content(std::move(body), "image/jpeg");
    });
    // Read-only: nothing here changes the service (the PLC's control block is Modbus's).
    const auto refuse = [](const httplib::Request&, httplib::Response& res) {
      res.status = 405;
      res.set_header("Allow", "GET, HEAD");
      res.set_content("the status page is read-only\n", "text/plain");
    };
    http.Post(".*", refuse);
    http.Put(".*", refuse);
    http.Patch(".*", refuse);
    http.Delete(".*", refuse);
    http.Options(".*", refuse);
  }
};

Result<std::unique_ptr<StatusServer>> StatusServer::start(const StatusPageConfig& config, StatusSources sources,
                                                          std::function<void()> thread_init) {
  if (!sources.feed) return Error{"status page: no feed"};
  auto renderer = FrameRenderer::create(sources.intrinsics);
  if (!renderer) return Error{"status page: " + renderer.error().message};
  auto impl = std::make_unique<Impl>(config, std::move(sources), std::move(thread_init), std::move(*renderer));
  Impl& s = *impl;
  s.routes();
  // SO_REUSEADDR (a restart binds again at once) but not httplib's default SO_REUSEPORT, with
  // which a second service on the same port would bind too and take half the connections.
  s.http.set_socket_options([](socket_t sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  s.http.new_task_queue = [&s] { return new WorkerPool(kWorkers, s.thread_init); };
  s.http.set_keep_alive_timeout(2);
  s.http.set_read_timeout(5);
  s.http.set_write_timeout(5);
  if (config.port == 0) {
    const int port = s.http.bind_to_any_port(config.bind_address);
    if (port <= 0) return Error{"status page: cannot listen on " + config.bind_address + " (any port)"};
    s.port = static_cast<uint16_t>(port);
  } else {
    if (!s.http.bind_to_port(config.bind_address, config.port))
      return Error{"status page: cannot listen on " + config.bind_address + ":" + std::to_string(config.port) +
                   " (in use, or not an address of this machine; status_page.port = 0 picks a free one)"};
    s.port = static_cast<uint16_t>(config.port);
  }
  s.renderer_thread = std::thread([&s] { s.render_loop(); });
  s.listener = std::thread([&s] {
    if (s.thread_init) s.thread_init();
    s.http.listen_after_bind();
    s.listener_done = true;
  });
  return std::unique_ptr<StatusServer>(new StatusServer(std::move(impl)));
}

StatusServer::StatusServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

StatusServer::~StatusServer() {
  // stop() only reaches a server already listening: wait for the listener to get there.
  while (!impl_->http.is_running() && !impl_->listener_done) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  impl_->http.stop();
  impl_->listener.join();
  {
    const std::lock_guard lock(impl_->mutex);
    impl_->stopping = true;
  }
  impl_->wake.notify_all();
  impl_->renderer_thread.join();
}

uint16_t StatusServer::port() const { return impl_->port; }

std::string StatusServer::url() const {
  return "http://" + impl_->config.bind_address + ":" + std::to_string(impl_->port) + "/";
}

}  // namespace dfgap::edge
