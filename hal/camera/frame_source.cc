#include "hal/camera/frame_source.h"

#include <cstdio>

namespace dfgap::camera {

LogFn stderr_log() {
  return [](const std::string& line) { std::fprintf(stderr, "camera: %s\n", line.c_str()); };
}

}  // namespace dfgap::camera
