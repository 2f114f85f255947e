#pragma once
// Any frame the sources deliver -> packed 8-bit RGB (R, G, B per pixel, width * 3 per line) in a
// caller's buffer (a pooled one, sized once). YUV and BGR go through OpenCV, MJPEG through
// libjpeg-turbo's TurboJPEG API (decoded straight into the buffer; its memory manager mallocs a
// few pools per image, the one allocation on the camera paths: no_allocation_test.cc);
// PNG (replay of still-image recordings only) through OpenCV's decoder, which allocates.
// YUV is taken as BT.601 limited range, what UVC cameras and vivid's defaults send. OpenCV runs
// its loops on TBB here, whose scheduler allocates now and then: a frame loop that must not
// allocate calls cv::setNumThreads(0) once at start-up (process-wide, so the application's
// choice, not this class's) and converts on its own thread.
#include <cstdint>
#include <memory>
#include <span>

#include "common/result.h"
#include "hal/camera/frame.h"

namespace dfgap::camera {

class RgbConverter {
 public:
  static Result<std::unique_ptr<RgbConverter>> create();
  ~RgbConverter();
  RgbConverter(const RgbConverter&) = delete;
  RgbConverter& operator=(const RgbConverter&) = delete;

  // rgb must hold width * height * 3 bytes. Error: a layout check_layout refuses, a frame
  // shorter than its format says, or a compressed frame that does not decode to the frame's size
  // (the message says which).
  Status convert(const Frame& frame, std::span<uint8_t> rgb);

 private:
  RgbConverter() = default;
  void* jpeg_ = nullptr;  // tjhandle
};

inline size_t rgb_bytes(const FrameFormat& f) { return size_t{f.width} * f.height * 3; }

}  // namespace dfgap::camera
