#include "hal/camera/open_source.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

#include "hal/camera/libcamera_source.h"
#include "hal/camera/reopening_source.h"
#include "hal/camera/replay_source.h"
#include "hal/camera/v4l2_source.h"

namespace dfgap::camera {
namespace {

template <class T>
Result<std::unique_ptr<FrameSource>> upcast(Result<std::unique_ptr<T>> r) {
  if (!r) return r.error();
  return std::unique_ptr<FrameSource>(std::move(*r));
}

// The fields every camera configuration shares.
template <class Config>
Config camera_config(const SourceOptions& o) {
  Config c;
  c.width = o.width;
  c.height = o.height;
  c.format = o.format;
  c.buffers = o.buffers;
  c.log = o.log;
  return c;
}

}  // namespace

Result<std::unique_ptr<FrameSource>> open_source(const std::string& spec, const SourceOptions& o) {
  const auto colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  const std::string arg = colon == std::string::npos ? "" : spec.substr(colon + 1);
  if (kind == "v4l2") {
    auto c = camera_config<V4l2Config>(o);
    c.device = arg.empty() ? "/dev/video0" : arg;
    c.fps = o.fps;
    return upcast(V4l2Source::open(c));
  }
  if (kind == "libcamera") {
    auto c = camera_config<LibcameraConfig>(o);
    c.camera_id = arg;
    return upcast(LibcameraSource::open(c));
  }
  if (kind == "replay") {
    ReplayConfig c;
    c.path = arg;
    c.paced = o.paced;
    c.image_fps = o.fps;
    c.loop = o.loop;
    c.log = o.log;
    return upcast(ReplaySource::open(c));
  }
  return Error{"source '" + spec + "': expected v4l2:DEVICE, libcamera:[ID] or replay:PATH"};
}

namespace {

// Not there at all (rather than there and refusing): the device node is missing, or libcamera
// lists no such camera.
bool camera_missing(const std::string& kind, const std::string& arg) {
  if (kind == "v4l2") return ::access((arg.empty() ? "/dev/video0" : arg).c_str(), F_OK) != 0;
  auto ids = list_libcamera_cameras();
  if (!ids) return false;
  return arg.empty() ? ids->empty() : std::find(ids->begin(), ids->end(), arg) == ids->end();
}

}  // namespace

Result<std::unique_ptr<FrameSource>> open_service_source(const std::string& spec, const SourceOptions& o,
                                                         bool& absent) {
  absent = false;
  const std::string kind = spec.substr(0, spec.find(':'));
  if (kind != "v4l2" && kind != "libcamera") return open_source(spec, o);
  const std::string arg = spec.find(':') == std::string::npos ? "" : spec.substr(spec.find(':') + 1);
  auto first = open_source(spec, o);
  if (!first) {
    if (!camera_missing(kind, arg)) return first.error();
    absent = true;
    o.log(spec + ": not there (" + first.error().message + "); waiting for it");
  }
  ReopeningConfig rc;
  rc.open = [spec, o] { return open_source(spec, o); };
  rc.name = spec;
  rc.format = first ? (*first)->format() : packed_format(o.width, o.height, o.format);
  rc.log = o.log;
  return std::unique_ptr<FrameSource>(
      new ReopeningSource(std::move(rc), first ? std::move(*first) : std::unique_ptr<FrameSource>()));
}

Status parse_size(const std::string& text, uint32_t& width, uint32_t& height) {
  unsigned w = 0, h = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%ux%u%c", &w, &h, &tail) != 2 || w == 0 || h == 0 || w > 16384 || h > 16384)
    return Error{"size '" + text + "': expected WIDTHxHEIGHT"};
  width = w;
  height = h;
  return Status::Ok();
}

}  // namespace dfgap::camera
