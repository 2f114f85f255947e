#pragma once
// RGB images to JPEG through libjpeg-turbo's TurboJPEG API (its SIMD encoder), for the status
// page's frame. The compressor handle is made once and freed with the encoder.
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "common/result.h"

namespace dfgap::edge {

class JpegEncoder {
 public:
  static Result<JpegEncoder> create(int quality = 80);  // 1..100

  // rgb: [height, width, 3]. out is resized to the JPEG's bytes (its capacity kept across calls).
  Status encode(std::span<const uint8_t> rgb, int width, int height, std::vector<uint8_t>& out);

 private:
  using Handle = std::unique_ptr<void, int (*)(void*)>;
  JpegEncoder(Handle handle, int quality) : handle_(std::move(handle)), quality_(quality) {}
  Handle handle_;
  int quality_;
};

}  // namespace dfgap::edge
