#include "hal/camera/v4l2_source.h"

#include <errno.h>
#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/eventfd.h>
#include <sys/mman.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <thread>

namespace dfgap::camera {
namespace {

int xioctl(int fd, unsigned long request, void* arg) {
  int r;
  do r = ::ioctl(fd, request, arg);
  while (r < 0 && errno == EINTR);
  return r;
}

std::string errno_text(int err) { return std::strerror(err); }

// Errors that mean the device is gone rather than busy.
bool is_gone(int err) { return err == ENODEV || err == ENXIO || err == EIO || err == EPIPE || err == EBADF; }

std::string cstr(const uint8_t* s, size_t n) { return std::string(reinterpret_cast<const char*>(s), strnlen(reinterpret_cast<const char*>(s), n)); }

uint32_t caps_of(const v4l2_capability& cap) {
  return (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
}

std::vector<uint32_t> capture_formats(int fd) {
  std::vector<uint32_t> out;
  for (uint32_t i = 0;; ++i) {
    v4l2_fmtdesc d{};
    d.index = i;
    d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(fd, VIDIOC_ENUM_FMT, &d) != 0) break;
    out.push_back(d.pixelformat);
  }
  return out;
}

}  // namespace

V4l2Source::Mapping::~Mapping() {
  if (addr) ::munmap(addr, length);
}

std::vector<V4l2DeviceInfo> list_v4l2_devices() {
  std::vector<std::filesystem::path> nodes;
  std::error_code ec;
  for (auto it = std::filesystem::directory_iterator("/dev", ec); !ec && it != std::filesystem::directory_iterator();
       it.increment(ec))
    if (it->path().filename().string().starts_with("video")) nodes.push_back(it->path());
  std::sort(nodes.begin(), nodes.end());
  std::vector<V4l2DeviceInfo> out;
  for (const auto& p : nodes) {
    UniqueFd fd(::open(p.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC));
    v4l2_capability cap{};
    if (!fd || xioctl(fd.get(), VIDIOC_QUERYCAP, &cap) != 0 || !(caps_of(cap) & V4L2_CAP_VIDEO_CAPTURE)) continue;
    V4l2DeviceInfo info{p.string(), cstr(cap.driver, sizeof cap.driver), cstr(cap.card, sizeof cap.card),
                        cstr(cap.bus_info, sizeof cap.bus_info), {}};
    for (uint32_t f : capture_formats(fd.get())) info.formats.push_back(fourcc_name(f));
    out.push_back(std::move(info));
  }
  return out;
}

V4l2Source::V4l2Source(const V4l2Config& config) : config_(config) {
  if (!config_.log) config_.log = stderr_log();
}

V4l2Source::~V4l2Source() { stop(); }

SourceStats V4l2Source::stats() const {
  std::lock_guard lock(stats_mutex_);
  return stats_;
}

Result<std::unique_ptr<V4l2Source>> V4l2Source::open(const V4l2Config& config) {
  if (config.buffers < 2) return Error{config.device + ": at least 2 buffers (asked for " + std::to_string(config.buffers) + ")"};
  std::unique_ptr<V4l2Source> src(new V4l2Source(config));
  if (Status s = src->start(); !s) return s.error();
  return src;
}

Status V4l2Source::start() {
  const std::string& dev = config_.device;
  fd_.reset(::open(dev.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC));
  if (!fd_) return Error{dev + ": cannot open: " + errno_text(errno)};
  const int fd = fd_.get();

  v4l2_capability cap{};
  if (xioctl(fd, VIDIOC_QUERYCAP, &cap) != 0) return Error{dev + ": not a V4L2 device: " + errno_text(errno)};
  const uint32_t caps = caps_of(cap);
  if (!(caps & V4L2_CAP_VIDEO_CAPTURE))
    return Error{dev + ": " + cstr(cap.card, sizeof cap.card) + " is not a single-planar capture device"};
  if (!(caps & V4L2_CAP_STREAMING)) return Error{dev + ": no streaming I/O"};
  std::error_code ec;
  const auto real = std::filesystem::canonical(dev, ec);
  description_ = dev + (ec || real.string() == dev ? "" : " (" + real.string() + ")") + ": " +
                 cstr(cap.driver, sizeof cap.driver) + " '" + cstr(cap.card, sizeof cap.card) + "' at " +
                 cstr(cap.bus_info, sizeof cap.bus_info);

  const uint32_t want = fourcc_of(config_.format);
  const auto offered = capture_formats(fd);
  if (std::find(offered.begin(), offered.end(), want) == offered.end()) {
    std::string list;
    for (uint32_t f : offered) list += (list.empty() ? "" : ", ") + fourcc_name(f);
    return Error{dev + ": does not offer " + fourcc_name(want) + " (offers " + list + ")"};
  }
  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  fmt.fmt.pix.width = config_.width;
  fmt.fmt.pix.height = config_.height;
  fmt.fmt.pix.pixelformat = want;
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  if (xioctl(fd, VIDIOC_S_FMT, &fmt) != 0) return Error{dev + ": VIDIOC_S_FMT: " + errno_text(errno)};
  const v4l2_pix_format& pix = fmt.fmt.pix;
  if (pix.pixelformat != want || pix.width != config_.width || pix.height != config_.height)
    return Error{dev + ": asked for " + std::to_string(config_.width) + "x" + std::to_string(config_.height) + " " +
                 fourcc_name(want) + ", the driver gives " + std::to_string(pix.width) + "x" +
                 std::to_string(pix.height) + " " + fourcc_name(pix.pixelformat)};
  format_ = FrameFormat{pix.width, pix.height, config_.format, pix.bytesperline, pix.sizeimage};
  if (!is_compressed(config_.format) && pix.sizeimage < image_bytes(format_))
    return Error{dev + ": driver's image size " + std::to_string(pix.sizeimage) + " is below " +
                 std::to_string(image_bytes(format_))};

  if (config_.fps > 0) {
    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(fd, VIDIOC_G_PARM, &parm) == 0 && (parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) {
      parm.parm.capture.timeperframe = {1, config_.fps};
      if (xioctl(fd, VIDIOC_S_PARM, &parm) != 0) return Error{dev + ": VIDIOC_S_PARM: " + errno_text(errno)};
    }
  }
  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(fd, VIDIOC_G_PARM, &parm) == 0 && parm.parm.capture.timeperframe.numerator > 0)
    fps_ = double(parm.parm.capture.timeperframe.denominator) / parm.parm.capture.timeperframe.numerator;
  // A rate the driver will not give is not fatal (the loop runs at what comes); said once, at setup.
  if (config_.fps > 0 && fps_ > 0 && std::abs(fps_ - config_.fps) > 0.05 * config_.fps && !lost_)
    config_.log(dev + ": asked for " + std::to_string(config_.fps) + " fps, the driver gives " + std::to_string(fps_).substr(0, 5));

  v4l2_requestbuffers req{};
  req.count = config_.buffers;
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (xioctl(fd, VIDIOC_REQBUFS, &req) != 0) return Error{dev + ": VIDIOC_REQBUFS: " + errno_text(errno)};
  if (req.count < 2) return Error{dev + ": the driver gave " + std::to_string(req.count) + " buffer(s), need 2"};
  buffers_.clear();
  buffers_.reserve(req.count);
  for (uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (xioctl(fd, VIDIOC_QUERYBUF, &b) != 0) return Error{dev + ": VIDIOC_QUERYBUF " + std::to_string(i) + ": " + errno_text(errno)};
    void* addr = ::mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd, b.m.offset);
    if (addr == MAP_FAILED) return Error{dev + ": mmap of buffer " + std::to_string(i) + ": " + errno_text(errno)};
    buffers_.emplace_back(addr, b.length);
  }
  for (uint32_t i = 0; i < buffers_.size(); ++i)
    if (!queue(i)) return Error{dev + ": VIDIOC_QBUF: " + errno_text(errno)};
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(fd, VIDIOC_STREAMON, &type) != 0) return Error{dev + ": VIDIOC_STREAMON: " + errno_text(errno)};
  held_ = -1;
  have_sequence_ = false;
  meta_.assign(buffers_.size(), Meta{});
  latest_.reset();
  capture_errno_ = 0;
  stop_event_.reset(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC));
  if (!stop_event_) return Error{dev + ": eventfd: " + errno_text(errno)};
  capture_ = std::thread([this] { capture_loop(); });
  return Status::Ok();
}

void V4l2Source::stop() {
  if (capture_.joinable()) {
    const uint64_t one = 1;
    [[maybe_unused]] ssize_t n = ::write(stop_event_.get(), &one, sizeof one);
    capture_.join();
  }
  if (fd_) {
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    xioctl(fd_.get(), VIDIOC_STREAMOFF, &type);
  }
  buffers_.clear();  // unmapped before the fd closes
  fd_.reset();
  held_ = -1;
}

int V4l2Source::driver_buffers() const {
  int n = 0;
  for (uint32_t i = 0; fd_ && i < buffers_.size(); ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (xioctl(fd_.get(), VIDIOC_QUERYBUF, &b) == 0 && (b.flags & V4L2_BUF_FLAG_QUEUED)) ++n;
  }
  return n;
}

bool V4l2Source::queue(uint32_t index) {
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_MMAP;
  b.index = index;
  return xioctl(fd_.get(), VIDIOC_QBUF, &b) == 0;
}

Grab V4l2Source::lose(const char* what, int err) {
  config_.log(config_.device + " lost (" + what + ": " + errno_text(err) + "); reopening with back-off");
  stop();
  lost_ = true;
  {
    std::lock_guard lock(stats_mutex_);
    ++stats_.lost;
  }
  lost_at_ = monotonic_now();
  backoff_ = config_.reopen_first;
  next_attempt_ = lost_at_ + backoff_;
  attempts_ = 0;
  return Grab::kLost;
}

Grab V4l2Source::try_reopen(std::chrono::milliseconds timeout) {
  const auto now = monotonic_now();
  if (now < next_attempt_) {
    std::this_thread::sleep_for(std::min<std::chrono::nanoseconds>(next_attempt_ - now, timeout));
    if (monotonic_now() < next_attempt_) return Grab::kTimeout;
  }
  ++attempts_;
  if (Status s = start(); !s) {
    stop();
    backoff_ = std::min(backoff_ * 2, config_.reopen_max);
    next_attempt_ = monotonic_now() + backoff_;
    return Grab::kTimeout;
  }
  lost_ = false;
  {
    std::lock_guard lock(stats_mutex_);
    ++stats_.reopened;
  }
  const double gone_s = std::chrono::duration<double>(monotonic_now() - lost_at_).count();
  config_.log(config_.device + " back after " + std::to_string(attempts_) + " attempt(s), " +
              std::to_string(gone_s).substr(0, std::to_string(gone_s).find('.') + 2) + " s");
  return Grab::kTimeout;
}

// The capture thread: dequeues each buffer as it is filled, offers it as the newest and requeues
// the one it displaces; stops on the stop event or when the device fails (the loop hears of it
// from take() and reports it).
void V4l2Source::capture_loop() {
  const int fd = fd_.get();
  auto failed = [&](const char* what, int err) {
    capture_what_ = what;
    capture_errno_ = err ? err : ENODEV;
    latest_.fail();
  };
  while (true) {
    pollfd p[2] = {{fd, POLLIN, 0}, {stop_event_.get(), POLLIN, 0}};
    if (::poll(p, 2, -1) < 0) {
      if (errno == EINTR) continue;
      return failed("poll", errno);
    }
    if (p[1].revents) return;
    if (p[0].revents & (POLLERR | POLLHUP | POLLNVAL)) return failed("poll", ENODEV);
    while (true) {
      v4l2_buffer b{};
      b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      b.memory = V4L2_MEMORY_MMAP;
      if (xioctl(fd, VIDIOC_DQBUF, &b) != 0) {
        if (errno == EAGAIN) break;
        if (is_gone(errno)) return failed("VIDIOC_DQBUF", errno);
        break;  // transient: poll again
      }
      const auto now = monotonic_now();
      std::unique_lock lock(stats_mutex_);
      // Sequence gaps between consecutive dequeued buffers are what the driver dropped (frames
      // displaced below were dequeued, so they make no gap).
      if (have_sequence_ && b.sequence > last_sequence_) stats_.dropped += b.sequence - last_sequence_ - 1;
      have_sequence_ = true;
      last_sequence_ = b.sequence;
      if (b.flags & V4L2_BUF_FLAG_ERROR) {
        ++stats_.rejected;
        lock.unlock();
        if (!queue(b.index)) return failed("VIDIOC_QBUF", errno);
        continue;
      }
      lock.unlock();
      Meta& m = meta_[b.index];
      m.sequence = b.sequence;
      m.bytes = std::min<size_t>(b.bytesused ? b.bytesused : buffers_[b.index].length, buffers_[b.index].length);
      m.t_monotonic = now;
      m.t_driver = std::chrono::seconds(b.timestamp.tv_sec) + std::chrono::microseconds(b.timestamp.tv_usec);
      const int displaced = latest_.offer(static_cast<int>(b.index));
      if (displaced >= 0) {
        {
          std::lock_guard count(stats_mutex_);
          ++stats_.skipped;
        }
        if (!queue(static_cast<uint32_t>(displaced))) return failed("VIDIOC_QBUF", errno);
      }
    }
  }
}

Grab V4l2Source::next(std::chrono::milliseconds timeout, Frame& frame) {
  if (lost_) {
    const Grab g = try_reopen(timeout);
    if (lost_) return g;
  }
  if (held_ >= 0) {
    if (!queue(static_cast<uint32_t>(held_))) return lose("VIDIOC_QBUF", errno);
    held_ = -1;
  }
  int index = -1;
  switch (latest_.take(timeout, index)) {
    case LatestBuffer::Take::kTimeout: return Grab::kTimeout;
    case LatestBuffer::Take::kFailed: return lose(capture_what_.load(), capture_errno_.load());
    case LatestBuffer::Take::kReady: break;
  }
  held_ = index;
  const Meta& m = meta_[static_cast<size_t>(index)];
  frame.data = {static_cast<const uint8_t*>(buffers_[static_cast<size_t>(index)].addr), m.bytes};
  frame.format = format_;
  frame.sequence = m.sequence;
  frame.t_monotonic = m.t_monotonic;
  frame.t_driver = m.t_driver;
  frame.buffer_index = static_cast<uint32_t>(index);
  {
    std::lock_guard lock(stats_mutex_);
    ++stats_.delivered;
  }
  return Grab::kFrame;
}

}  // namespace dfgap::camera
