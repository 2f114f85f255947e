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
  uint32_t fps = 30;  // replay of an image folder: the rate its images are given
  uint32_t buffers = 4;
  bool paced = false;  // replay only
  bool loop = false;   // replay only
  LogFn log = stderr_log();
};

Result<std::unique_ptr<FrameSource>> open_source(const std::string& spec, const SourceOptions& options);
// The service's source: a camera (v4l2:, libcamera:) comes wrapped in a ReopeningSource, so that it
// may go away and come back; one that is not there at all yet is waited for the same way (`absent`
// set). Error: a replay that cannot be opened, or a camera that is there and refuses the
// configuration (a format or size it does not offer): configuration errors, not losses.
Result<std::unique_ptr<FrameSource>> open_service_source(const std::string& spec, const SourceOptions& options,
                                                         bool& absent);
// "640x480" -> width, height. Error names the text.
Status parse_size(const std::string& text, uint32_t& width, uint32_t& height);

}  // namespace dfgap::camera
