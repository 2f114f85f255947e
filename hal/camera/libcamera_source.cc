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

#include <libcamera/libcamera.h>

#include "common/unique_fd.h"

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

  // Completed requests, written by libcamera's thread, read by the loop: a fixed ring.
  std::mutex ring_mutex;
  std::array<uint32_t, kMaxBuffers> ring{};
  size_t ring_head = 0, ring_count = 0;

  int held = -1;
  bool have_sequence = false;
  uint64_t last_sequence = 0;
  SourceStats stats;

  ~Impl() {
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
};

LibcameraSource::LibcameraSource(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
LibcameraSource::~LibcameraSource() = default;
FrameFormat LibcameraSource::format() const { return impl_->format; }
SourceStats LibcameraSource::stats() const { return impl_->stats; }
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
  if (!impl->event) return Error{std::string("eventfd: ") + std::strerror(errno)};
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
    if (!d.requeue(static_cast<uint32_t>(d.held))) {
      d.config.log("libcamera: " + d.camera->id() + ": cannot requeue a request");
      ++d.stats.lost;
      d.held = -1;
      return Grab::kLost;
    }
    d.held = -1;
  }
  pollfd p{d.event.get(), POLLIN, 0};
  const int r = ::poll(&p, 1, static_cast<int>(timeout.count()));
  if (r <= 0) return Grab::kTimeout;
  uint64_t count = 0;
  [[maybe_unused]] ssize_t n = ::read(d.event.get(), &count, sizeof count);
  std::array<uint32_t, kMaxBuffers> done{};
  size_t ndone = 0;
  {
    std::lock_guard lock(d.ring_mutex);
    while (d.ring_count > 0) {
      done[ndone++] = d.ring[d.ring_head];
      d.ring_head = (d.ring_head + 1) % kMaxBuffers;
      --d.ring_count;
    }
  }
  int newest = -1;
  for (size_t i = 0; i < ndone; ++i) {
    lc::Request* req = d.requests[done[i]].get();
    const lc::FrameMetadata& md = req->buffers().begin()->second->metadata();
    if (d.have_sequence && md.sequence > d.last_sequence) d.stats.dropped += md.sequence - d.last_sequence - 1;
    d.have_sequence = true;
    d.last_sequence = md.sequence;
    if (md.status != lc::FrameMetadata::FrameSuccess) {
      ++d.stats.rejected;
      d.requeue(done[i]);
      continue;
    }
    if (newest >= 0) {
      ++d.stats.skipped;
      d.requeue(static_cast<uint32_t>(newest));
    }
    newest = static_cast<int>(done[i]);
  }
  if (newest < 0) return Grab::kTimeout;
  d.held = newest;
  lc::Request* req = d.requests[static_cast<size_t>(newest)].get();
  const lc::FrameMetadata& md = req->buffers().begin()->second->metadata();
  size_t used = 0;
  for (const auto& plane : md.planes()) used += plane.bytesused;
  frame.data = {d.plane0[static_cast<size_t>(newest)], std::min<size_t>(used, d.format.bytes ? d.format.bytes : used)};
  frame.format = d.format;
  frame.sequence = md.sequence;
  frame.t_monotonic = monotonic_now();
  frame.t_driver = std::chrono::nanoseconds(md.timestamp);
  frame.buffer_index = static_cast<uint32_t>(newest);
  ++d.stats.delivered;
  return Grab::kFrame;
}

}  // namespace dfgap::camera
