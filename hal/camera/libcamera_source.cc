#include "hal/camera/libcamera_source.h"

#include <errno.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/mman.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cstring>
#include <map>
#include <mutex>
#include <thread>

#include <libcamera/libcamera.h>

#include "common/unique_fd.h"
#include "hal/camera/latest_buffer.h"

namespace dfgap::camera {
namespace lc = libcamera;
namespace {

Result<lc::PixelFormat> libcamera_format(PixelFormat f) {
  switch (f) {
    case PixelFormat::kYUYV: return lc::formats::YUYV;
    case PixelFormat::kUYVY: return lc::formats::UYVY;
    case PixelFormat::kNV12: return lc::formats::NV12;
    // libcamera names packed RGB by its little-endian word: BGR888 is R, G, B in memory.
    case PixelFormat::kRGB24: return lc::formats::BGR888;
    case PixelFormat::kBGR24: return lc::formats::RGB888;
    case PixelFormat::kMJPEG: return lc::formats::MJPEG;
    case PixelFormat::kPNG: break;
  }
  return Error{"libcamera has no " + std::string(name_of(f)) + " format"};
}

// The camera manager is one per process (libcamera allows a single instance).
struct Manager {
  std::unique_ptr<lc::CameraManager> cm;
  static Result<std::shared_ptr<Manager>> get() {
    static std::mutex mutex;
    static std::weak_ptr<Manager> current;
    std::lock_guard lock(mutex);
    if (auto m = current.lock()) return m;
    auto m = std::make_shared<Manager>();
    m->cm = std::make_unique<lc::CameraManager>();
    if (const int r = m->cm->start(); r != 0) return Error{std::string("libcamera: camera manager: ") + std::strerror(-r)};
    current = m;
    return m;
  }
  ~Manager() {
    if (cm) cm->stop();
  }
};

struct Mapping {
  void* addr = nullptr;
  size_t length = 0;
  Mapping(void* a, size_t l) : addr(a), length(l) {}
  Mapping(Mapping&& o) noexcept : addr(o.addr), length(o.length) { o.addr = nullptr; }
  Mapping& operator=(Mapping&&) = delete;
  ~Mapping() {
    if (addr) ::munmap(addr, length);
  }
};

constexpr size_t kMaxBuffers = 32;

}  // namespace

Result<std::vector<std::string>> list_libcamera_cameras() {
  auto m = Manager::get();
  if (!m) return m.error();
  std::vector<std::string> ids;
  for (const auto& c : (*m)->cm->cameras()) ids.push_back(c->id());
  return ids;
}

struct LibcameraSource::Impl {
  LibcameraConfig config;
  std::shared_ptr<Manager> manager;
  std::shared_ptr<lc::Camera> camera;
  bool acquired = false, started = false;
  std::unique_ptr<lc::CameraConfiguration> camera_config;
  lc::Stream* stream = nullptr;
  std::unique_ptr<lc::FrameBufferAllocator> allocator;
  std::vector<std::unique_ptr<lc::Request>> requests;
  std::vector<Mapping> mappings;
  std::vector<const uint8_t*> plane0;  // per request: its buffer's first plane in the mapping
  FrameFormat format;
  std::string description;
  UniqueFd event;  // the callback's doorbell
  UniqueFd stop_event;
  std::thread capture;
  LatestBuffer latest;
  std::array<std::chrono::nanoseconds, kMaxBuffers> completed_at{};  // when our thread got each request
  std::mutex stats_mutex;

  // Completed requests, written by libcamera's thread, read by the loop: a fixed ring.
  std::mutex ring_mutex;
  std::array<uint32_t, kMaxBuffers> ring{};
  size_t ring_head = 0, ring_count = 0;

  int held = -1;
  bool failed_reported = false;
  bool have_sequence = false;
  uint64_t last_sequence = 0;
  SourceStats stats;

  ~Impl() {
    if (capture.joinable()) {
      const uint64_t one = 1;
      [[maybe_unused]] ssize_t n = ::write(stop_event.get(), &one, sizeof one);
      capture.join();
    }
    if (camera) camera->requestCompleted.disconnect(this);
    if (started) camera->stop();
    requests.clear();
    mappings.clear();
    if (allocator && stream) allocator->free(stream);
    allocator.reset();
    if (acquired) camera->release();
    camera.reset();
  }

  // libcamera's thread: no work here, only the hand-off.
  void on_completed(lc::Request* request) {
    if (request->status() == lc::Request::RequestCancelled) return;
    {
      std::lock_guard lock(ring_mutex);
      ring[(ring_head + ring_count) % kMaxBuffers] = static_cast<uint32_t>(request->cookie());
      ++ring_count;
    }
    const uint64_t one = 1;
    [[maybe_unused]] ssize_t n = ::write(event.get(), &one, sizeof one);
  }

  bool requeue(uint32_t index) {
    lc::Request* r = requests[index].get();
    r->reuse(lc::Request::ReuseBuffers);
    return camera->queueRequest(r) == 0;
  }

  // Our capture thread: completed requests from the ring; the newest is offered to the loop, the
  // one it displaces (and any failed one) requeued at once.
  void capture_loop() {
    while (true) {
      pollfd p[2] = {{event.get(), POLLIN, 0}, {stop_event.get(), POLLIN, 0}};
      if (::poll(p, 2, -1) < 0 && errno != EINTR) return latest.fail();
      if (p[1].revents) return;
      if (!(p[0].revents & POLLIN)) continue;
      uint64_t count = 0;
      [[maybe_unused]] ssize_t n = ::read(event.get(), &count, sizeof count);
      std::array<uint32_t, kMaxBuffers> done{};
      size_t ndone = 0;
      {
        std::lock_guard lock(ring_mutex);
        while (ring_count > 0) {
          done[ndone++] = ring[ring_head];
          ring_head = (ring_head + 1) % kMaxBuffers;
          --ring_count;
        }
      }
      for (size_t i = 0; i < ndone; ++i) {
        const lc::FrameMetadata& md = requests[done[i]]->buffers().begin()->second->metadata();
        std::unique_lock lock(stats_mutex);
        if (have_sequence && md.sequence > last_sequence) stats.dropped += md.sequence - last_sequence - 1;
        have_sequence = true;
        last_sequence = md.sequence;
        if (md.status != lc::FrameMetadata::FrameSuccess) {
          ++stats.rejected;
          lock.unlock();
          if (!requeue(done[i])) return latest.fail();
          continue;
        }
        lock.unlock();
        completed_at[done[i]] = monotonic_now();
        const int displaced = latest.offer(static_cast<int>(done[i]));
        if (displaced >= 0) {
          {
            std::lock_guard count_lock(stats_mutex);
            ++stats.skipped;
          }
          if (!requeue(static_cast<uint32_t>(displaced))) return latest.fail();
        }
      }
    }
  }
};

LibcameraSource::LibcameraSource(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
LibcameraSource::~LibcameraSource() = default;
FrameFormat LibcameraSource::format() const { return impl_->format; }
SourceStats LibcameraSource::stats() const {
  std::lock_guard lock(impl_->stats_mutex);
  return impl_->stats;
}
std::string LibcameraSource::description() const { return impl_->description; }

Result<std::unique_ptr<LibcameraSource>> LibcameraSource::open(const LibcameraConfig& config) {
  if (config.buffers < 2 || config.buffers > kMaxBuffers)
    return Error{"libcamera: buffers must be 2.." + std::to_string(kMaxBuffers)};
  auto want = libcamera_format(config.format);
  if (!want) return want.error();
  auto impl = std::make_unique<Impl>();
  impl->config = config;
  if (!impl->config.log) impl->config.log = stderr_log();
  auto manager = Manager::get();
  if (!manager) return manager.error();
  impl->manager = *manager;
  lc::CameraManager& cm = *impl->manager->cm;
  if (config.camera_id.empty()) {
    const auto cams = cm.cameras();
    if (cams.empty()) return Error{"libcamera: no camera"};
    impl->camera = cams.front();
  } else {
    impl->camera = cm.get(config.camera_id);
    if (!impl->camera) return Error{"libcamera: no camera '" + config.camera_id + "'"};
  }
  lc::Camera& cam = *impl->camera;
  const std::string id = cam.id();
  if (cam.acquire() != 0) return Error{"libcamera: " + id + ": in use by another process"};
  impl->acquired = true;

  impl->camera_config = cam.generateConfiguration({lc::StreamRole::VideoRecording});
  if (!impl->camera_config || impl->camera_config->size() != 1) return Error{"libcamera: " + id + ": no video stream"};
  lc::StreamConfiguration& sc = impl->camera_config->at(0);
  sc.pixelFormat = *want;
  sc.size = lc::Size(config.width, config.height);
  sc.bufferCount = config.buffers;
  const auto validated = impl->camera_config->validate();
  if (validated == lc::CameraConfiguration::Invalid) return Error{"libcamera: " + id + ": configuration invalid"};
  if (sc.pixelFormat != *want || sc.size.width != config.width || sc.size.height != config.height)
    return Error{"libcamera: " + id + ": asked for " + std::to_string(config.width) + "x" +
                 std::to_string(config.height) + " " + want->toString() + ", the camera proposes " + sc.toString()};
  if (sc.bufferCount > kMaxBuffers) return Error{"libcamera: " + id + ": " + std::to_string(sc.bufferCount) + " buffers"};
  if (const int r = cam.configure(impl->camera_config.get()); r != 0)
    return Error{"libcamera: " + id + ": configure: " + std::strerror(-r)};
  impl->stream = sc.stream();
  impl->format = FrameFormat{sc.size.width, sc.size.height, config.format, sc.stride, sc.frameSize};

  impl->allocator = std::make_unique<lc::FrameBufferAllocator>(impl->camera);
  if (impl->allocator->allocate(impl->stream) < 0) return Error{"libcamera: " + id + ": cannot allocate buffers"};
  const auto& buffers = impl->allocator->buffers(impl->stream);
  // Map each buffer's dmabuf once (planes of one buffer usually share it).
  std::map<int, const uint8_t*> mapped;
  for (size_t i = 0; i < buffers.size(); ++i) {
    lc::FrameBuffer* fb = buffers[i].get();
    const auto& planes = fb->planes();
    if (planes.empty()) return Error{"libcamera: " + id + ": a buffer without planes"};
    size_t span = 0;
    for (const auto& p : planes)
      if (p.fd.get() == planes[0].fd.get()) span = std::max<size_t>(span, size_t{p.offset} + p.length);
    const int fd = planes[0].fd.get();
    if (!mapped.count(fd)) {
      void* addr = ::mmap(nullptr, span, PROT_READ, MAP_SHARED, fd, 0);
      if (addr == MAP_FAILED) return Error{"libcamera: " + id + ": mmap: " + std::strerror(errno)};
      impl->mappings.emplace_back(addr, span);
      mapped[fd] = static_cast<const uint8_t*>(addr);
    }
    impl->plane0.push_back(mapped[fd] + planes[0].offset);
    auto request = cam.createRequest(i);
    if (!request || request->addBuffer(impl->stream, fb) != 0)
      return Error{"libcamera: " + id + ": cannot make request " + std::to_string(i)};
    impl->requests.push_back(std::move(request));
  }
  if (impl->requests.size() > kMaxBuffers) return Error{"libcamera: " + id + ": too many buffers"};
  impl->event.reset(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC));
  impl->stop_event.reset(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC));
  if (!impl->event || !impl->stop_event) return Error{std::string("eventfd: ") + std::strerror(errno)};
  impl->capture = std::thread([d = impl.get()] { d->capture_loop(); });
  cam.requestCompleted.connect(impl.get(), &Impl::on_completed);
  if (const int r = cam.start(); r != 0) return Error{"libcamera: " + id + ": start: " + std::strerror(-r)};
  impl->started = true;
  for (auto& r : impl->requests)
    if (cam.queueRequest(r.get()) != 0) return Error{"libcamera: " + id + ": cannot queue a request"};
  impl->description = "libcamera " + id + ": " + sc.toString() + ", " + std::to_string(impl->requests.size()) + " buffers";
  return std::unique_ptr<LibcameraSource>(new LibcameraSource(std::move(impl)));
}

Grab LibcameraSource::next(std::chrono::milliseconds timeout, Frame& frame) {
  Impl& d = *impl_;
  if (d.held >= 0) {
    if (!d.requeue(static_cast<uint32_t>(d.held))) d.latest.fail();
    d.held = -1;
  }
  int newest = -1;
  switch (d.latest.take(timeout, newest)) {
    case LatestBuffer::Take::kTimeout: return Grab::kTimeout;
    case LatestBuffer::Take::kFailed:
      if (!d.failed_reported) {
        d.config.log("libcamera: " + d.camera->id() + ": cannot requeue requests; the camera is lost");
        std::lock_guard lock(d.stats_mutex);
        ++d.stats.lost;
        d.failed_reported = true;
        return Grab::kLost;
      }
      std::this_thread::sleep_for(timeout);
      return Grab::kTimeout;
    case LatestBuffer::Take::kReady: break;
  }
  d.held = newest;
  lc::Request* req = d.requests[static_cast<size_t>(newest)].get();
  const lc::FrameMetadata& md = req->buffers().begin()->second->metadata();
  size_t used = 0;
  for (const auto& plane : md.planes()) used += plane.bytesused;
  frame.data = {d.plane0[static_cast<size_t>(newest)], std::min<size_t>(used, d.format.bytes ? d.format.bytes : used)};
  frame.format = d.format;
  frame.sequence = md.sequence;
  frame.t_monotonic = d.completed_at[static_cast<size_t>(newest)];
  frame.t_driver = std::chrono::nanoseconds(md.timestamp);
  frame.buffer_index = static_cast<uint32_t>(newest);
  {
    std::lock_guard lock(d.stats_mutex);
    ++d.stats.delivered;
  }
  return Grab::kFrame;
}

}  // namespace dfgap::camera
