#include "app/edge/jpeg_encoder.h"

#include <string>

#include <turbojpeg.h>

namespace dfgap::edge {

Result<JpegEncoder> JpegEncoder::create(int quality) {
  if (quality < 1 || quality > 100) return Error{"JPEG quality " + std::to_string(quality) + " is not within 1..100"};
  tjhandle h = tjInitCompress();
  if (!h) return Error{std::string("libjpeg-turbo: cannot make a compressor: ") + tjGetErrorStr2(nullptr)};
  return JpegEncoder(Handle(h, tjDestroy), quality);
}

Status JpegEncoder::encode(std::span<const uint8_t> rgb, int width, int height, std::vector<uint8_t>& out) {
  if (width <= 0 || height <= 0 || rgb.size() < size_t(width) * size_t(height) * 3)
    return Error{"JPEG: " + std::to_string(rgb.size()) + " bytes are no " + std::to_string(width) + "x" +
                 std::to_string(height) + " RGB image"};
  // The worst-case size up front, so that TurboJPEG writes into our buffer and never reallocates it.
  const unsigned long bound = tjBufSize(width, height, TJSAMP_420);
  out.resize(bound);
  unsigned char* dst = out.data();
  unsigned long size = bound;
  if (tjCompress2(handle_.get(), rgb.data(), width, 0, height, TJPF_RGB, &dst, &size, TJSAMP_420, quality_,
                  TJFLAG_NOREALLOC) != 0)
    return Error{std::string("libjpeg-turbo: ") + tjGetErrorStr2(handle_.get())};
  out.resize(size);
  return Status::Ok();
}

}  // namespace dfgap::edge
