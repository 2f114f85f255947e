#pragma once
// A V4L2 capture device streamed through mmap buffers. The latest-frame policy: a capture thread
// dequeues every buffer as the driver fills it, keeps the newest for the loop and gives the one
// it displaces straight back (latest_buffer.h), so the loop never works on a stale frame and the
// driver's queue stays full however slow the loop is (a slow loop costs skipped frames, not
// driver drops). A device that goes away (unplug, driver unbound) is reported once, closed, and
// reopened by path with exponential back-off on later calls to next().
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "common/result.h"
#include "common/unique_fd.h"
#include "hal/camera/frame_source.h"
#include "hal/camera/latest_buffer.h"

namespace dfgap::camera {

struct V4l2Config {
  std::string device = "/dev/video0";  // or a /dev/v4l/by-id/ or by-path/ link: it follows the camera
  uint32_t width = 640;
  uint32_t height = 480;
  PixelFormat format = PixelFormat::kYUYV;
  uint32_t fps = 30;      // 0: keep the driver's rate
  uint32_t buffers = 4;   // mmap buffers asked for (the driver may give more)
  std::chrono::milliseconds reopen_first{100};
  std::chrono::milliseconds reopen_max{2000};
  LogFn log = stderr_log();
};

struct V4l2DeviceInfo {
  std::string path;
  std::string driver, card, bus_info;
  std::vector<std::string> formats;  // fourcc names the device captures
};

// Capture devices under /dev (video*); others (outputs, metadata nodes) are left out.
std::vector<V4l2DeviceInfo> list_v4l2_devices();

class V4l2Source : public FrameSource {
 public:
  // Error: the device cannot capture, does not offer the format or size, or will not stream.
  static Result<std::unique_ptr<V4l2Source>> open(const V4l2Config& config);
  ~V4l2Source() override;
  V4l2Source(const V4l2Source&) = delete;
  V4l2Source& operator=(const V4l2Source&) = delete;

  FrameFormat format() const override { return format_; }
  Grab next(std::chrono::milliseconds timeout, Frame& frame) override;
  SourceStats stats() const override;
  std::string description() const override { return description_; }
  double fps() const { return fps_; }  // the rate the driver accepted (0: unknown)
  size_t buffer_count() const { return buffers_.size(); }
  // Buffers queued for the driver to fill now (not the filled ones waiting to be dequeued): a
  // diagnostic of the latest-frame policy, which keeps this at buffer_count() - 2 while the loop
  // holds a frame and another waits for it.
  int driver_buffers() const;

 private:
  struct Mapping {
    void* addr = nullptr;
    size_t length = 0;
    Mapping() = default;
    Mapping(void* a, size_t l) : addr(a), length(l) {}
    Mapping(Mapping&& o) noexcept : addr(o.addr), length(o.length) { o.addr = nullptr; }
    Mapping& operator=(Mapping&&) = delete;
    ~Mapping();
  };
  // What the capture thread saw of each buffer when it dequeued it.
  struct Meta {
    uint64_t sequence = 0;
    size_t bytes = 0;
    std::chrono::nanoseconds t_monotonic{}, t_driver{};
  };
  explicit V4l2Source(const V4l2Config& config);
  Status start();  // open, negotiate, map, queue, stream on, capture thread
  void stop();     // capture thread joined, stream off, unmap, close
  void capture_loop();
  Grab lose(const char* what, int err);
  Grab try_reopen(std::chrono::milliseconds timeout);
  bool queue(uint32_t index);

  V4l2Config config_;
  UniqueFd fd_;
  UniqueFd stop_event_;  // wakes the capture thread to end
  std::vector<Mapping> buffers_;
  std::vector<Meta> meta_;  // per buffer, written before offer(), read after take()
  FrameFormat format_;
  std::string description_;
  double fps_ = 0;
  LatestBuffer latest_;
  std::thread capture_;
  std::atomic<int> capture_errno_{0};  // why the capture thread stopped
  std::atomic<const char*> capture_what_{""};
  int held_ = -1;  // the buffer the loop holds, queued again at the next call
  bool have_sequence_ = false;  // capture thread's
  uint64_t last_sequence_ = 0;  // capture thread's
  bool lost_ = false;
  std::chrono::nanoseconds lost_at_{}, next_attempt_{};
  std::chrono::milliseconds backoff_{};
  uint64_t attempts_ = 0;
  mutable std::mutex stats_mutex_;
  SourceStats stats_;
};

}  // namespace dfgap::camera
