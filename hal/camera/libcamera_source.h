#pragma once
// A camera through libcamera 0.0.3 (libcamera_source.cc is the only file that includes it). At
// open: the camera manager, one stream configured with a buffer count, its buffers allocated and
// mapped once, one request per buffer created once. libcamera's completion callback only hands
// the finished request on (a fixed ring and an eventfd) and returns; our capture thread keeps the
// newest for the loop and requeues the one it displaces (latest_buffer.h, the same latest-frame
// policy as V4L2); the loop requeues the request it held at its next call.
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "common/result.h"
#include "hal/camera/frame_source.h"

namespace dfgap::camera {

struct LibcameraConfig {
  std::string camera_id;  // empty: the first camera libcamera lists
  uint32_t width = 640;
  uint32_t height = 480;
  PixelFormat format = PixelFormat::kRGB24;
  uint32_t buffers = 4;
  LogFn log = stderr_log();
};

// The ids of the cameras libcamera sees. Error: the camera manager does not start.
Result<std::vector<std::string>> list_libcamera_cameras();

class LibcameraSource : public FrameSource {
 public:
  // Error: no such camera, the configuration is rejected or adjusted to another size or format
  // (the message says what libcamera proposed), or buffers cannot be allocated or mapped.
  static Result<std::unique_ptr<LibcameraSource>> open(const LibcameraConfig& config);
  ~LibcameraSource() override;
  LibcameraSource(const LibcameraSource&) = delete;
  LibcameraSource& operator=(const LibcameraSource&) = delete;

  FrameFormat format() const override;
  Grab next(std::chrono::milliseconds timeout, Frame& frame) override;
  SourceStats stats() const override;
  std::string description() const override;

 private:
  struct Impl;
  explicit LibcameraSource(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace dfgap::camera
