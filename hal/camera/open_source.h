#pragma once
// A source named in the configuration or on a command line: "v4l2:/dev/video0" (or a
// /dev/v4l/by-id/ link), "libcamera:" (the first camera) or "libcamera:ID", "replay:PATH".
#include <memory>
#include <string>

#include "common/result.h"
#include "hal/camera/frame_source.h"

namespace dfgap::camera {

struct SourceOptions {
  uint32_t width = 640;
  uint32_t height = 480;
  PixelFormat format = PixelFormat::kYUYV;
  uint32_t fps = 30;
  uint32_t buffers = 4;
  bool paced = false;  // replay only
  bool loop = false;   // replay only
  LogFn log = stderr_log();
};

Result<std::unique_ptr<FrameSource>> open_source(const std::string& spec, const SourceOptions& options);
// "640x480" -> width, height. Error names the text.
Status parse_size(const std::string& text, uint32_t& width, uint32_t& height);

}  // namespace dfgap::camera
