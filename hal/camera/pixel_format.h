#pragma once
// The pixel formats the camera path negotiates and records, with their V4L2 fourccs (the
// recording format stores the fourcc, so a file names its layout without our enum).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "common/result.h"

namespace dfgap::camera {

enum class PixelFormat : uint8_t { kYUYV, kUYVY, kNV12, kRGB24, kBGR24, kMJPEG, kPNG };

uint32_t fourcc_of(PixelFormat format);
Result<PixelFormat> format_from_fourcc(uint32_t fourcc);
Result<PixelFormat> format_from_name(std::string_view name);  // "YUYV", "NV12", "RGB24", ...
std::string_view name_of(PixelFormat format);
std::string fourcc_name(uint32_t fourcc);  // "YUYV", or the hex value when not printable
// Compressed formats carry a variable number of bytes per frame; the others a fixed image.
bool is_compressed(PixelFormat format);

// A frame's geometry. stride is the bytes per line of the first plane (NV12's chroma plane has
// the same stride); bytes the size of an uncompressed image, or the most a compressed one takes.
struct FrameFormat {
  uint32_t width = 0;
  uint32_t height = 0;
  PixelFormat pixel_format = PixelFormat::kYUYV;
  uint32_t stride = 0;
  size_t bytes = 0;
};

// The tightly packed geometry (stride = width * bytes per pixel); MJPEG and PNG get a bound.
FrameFormat packed_format(uint32_t width, uint32_t height, PixelFormat format);
// The bytes an uncompressed image of this geometry must have (0 for compressed formats).
size_t image_bytes(const FrameFormat& format);
// The bytes of one line of an uncompressed image, without padding (0 for compressed formats).
size_t row_bytes(uint32_t width, PixelFormat format);
// Error naming what an uncompressed geometry's conversion could not survive: a stride shorter
// than a line, an odd width or height where the format shares chroma between pixels. Compressed
// formats carry their own layout and always pass.
Status check_layout(const FrameFormat& format);

}  // namespace dfgap::camera
