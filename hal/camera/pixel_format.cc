#include "hal/camera/pixel_format.h"

#include <linux/videodev2.h>

#include <array>
#include <cstdio>

namespace dfgap::camera {
namespace {

struct Entry {
  PixelFormat format;
  uint32_t fourcc;
  std::string_view name;
};

// PNG has no V4L2 fourcc: recordings of still images use our own ('P','N','G',' ').
constexpr uint32_t kPngFourcc = v4l2_fourcc('P', 'N', 'G', ' ');

constexpr std::array<Entry, 7> kEntries{{
    {PixelFormat::kYUYV, V4L2_PIX_FMT_YUYV, "YUYV"},
    {PixelFormat::kUYVY, V4L2_PIX_FMT_UYVY, "UYVY"},
    {PixelFormat::kNV12, V4L2_PIX_FMT_NV12, "NV12"},
    {PixelFormat::kRGB24, V4L2_PIX_FMT_RGB24, "RGB24"},
    {PixelFormat::kBGR24, V4L2_PIX_FMT_BGR24, "BGR24"},
    {PixelFormat::kMJPEG, V4L2_PIX_FMT_MJPEG, "MJPEG"},
    {PixelFormat::kPNG, kPngFourcc, "PNG"},
}};

const Entry& entry(PixelFormat format) { return kEntries[static_cast<size_t>(format)]; }

}  // namespace

uint32_t fourcc_of(PixelFormat format) { return entry(format).fourcc; }
std::string_view name_of(PixelFormat format) { return entry(format).name; }

Result<PixelFormat> format_from_fourcc(uint32_t fourcc) {
  for (const Entry& e : kEntries)
    if (e.fourcc == fourcc) return e.format;
  // JPEG is MJPEG's older name; some UVC cameras report it.
  if (fourcc == V4L2_PIX_FMT_JPEG) return PixelFormat::kMJPEG;
  return Error{"unsupported pixel format " + fourcc_name(fourcc)};
}

Result<PixelFormat> format_from_name(std::string_view name) {
  for (const Entry& e : kEntries)
    if (e.name == name) return e.format;
  return Error{"unknown pixel format '" + std::string(name) + "' (YUYV, UYVY, NV12, RGB24, BGR24, MJPEG, PNG)"};
}

std::string fourcc_name(uint32_t fourcc) {
  std::string s;
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((fourcc >> (8 * i)) & 0xff);
    if (c < 0x20 || c > 0x7e) {
      char hex[16];
      std::snprintf(hex, sizeof hex, "0x%08x", fourcc);
      return hex;
    }
    s += c;
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

bool is_compressed(PixelFormat format) { return format == PixelFormat::kMJPEG || format == PixelFormat::kPNG; }

FrameFormat packed_format(uint32_t width, uint32_t height, PixelFormat format) {
  FrameFormat f{width, height, format, 0, 0};
  const size_t pixels = size_t{width} * height;
  switch (format) {
    case PixelFormat::kYUYV:
    case PixelFormat::kUYVY: f.stride = width * 2; break;
    case PixelFormat::kNV12: f.stride = width; break;
    case PixelFormat::kRGB24:
    case PixelFormat::kBGR24: f.stride = width * 3; break;
    case PixelFormat::kMJPEG:
    case PixelFormat::kPNG: f.stride = 0; break;
  }
  // A compressed frame's bound: an uncompressed RGB image plus headers (worst-case JPEG at
  // quality 100 stays under it; PNG's worst case adds a few bytes per line).
  f.bytes = is_compressed(format) ? pixels * 3 + height * 8 + 65536 : image_bytes(f);
  return f;
}

size_t row_bytes(uint32_t width, PixelFormat format) {
  switch (format) {
    case PixelFormat::kYUYV:
    case PixelFormat::kUYVY: return size_t{width} * 2;
    case PixelFormat::kNV12: return width;
    case PixelFormat::kRGB24:
    case PixelFormat::kBGR24: return size_t{width} * 3;
    case PixelFormat::kMJPEG:
    case PixelFormat::kPNG: return 0;
  }
  return 0;
}

Status check_layout(const FrameFormat& f) {
  if (is_compressed(f.pixel_format)) return Status::Ok();
  // Built only on the way out: the frame loop checks every frame and must not allocate.
  const auto what = [&f] {
    return std::to_string(f.width) + "x" + std::to_string(f.height) + " " + std::string(name_of(f.pixel_format));
  };
  if (f.width == 0 || f.height == 0) return Error{what() + ": no pixels"};
  // 4:2:2 and 4:2:0 share one chroma sample between two pixels (and NV12 between two lines).
  const bool pairs = f.pixel_format == PixelFormat::kYUYV || f.pixel_format == PixelFormat::kUYVY ||
                     f.pixel_format == PixelFormat::kNV12;
  if (pairs && f.width % 2) return Error{what() + ": the width must be even"};
  if (f.pixel_format == PixelFormat::kNV12 && f.height % 2) return Error{what() + ": the height must be even"};
  const size_t row = row_bytes(f.width, f.pixel_format);
  if (f.stride < row)
    return Error{what() + ": stride " + std::to_string(f.stride) + " is shorter than a line (" + std::to_string(row) +
                 " bytes)"};
  return Status::Ok();
}

size_t image_bytes(const FrameFormat& f) {
  switch (f.pixel_format) {
    case PixelFormat::kNV12: return size_t{f.stride} * f.height + size_t{f.stride} * ((f.height + 1) / 2);
    case PixelFormat::kMJPEG:
    case PixelFormat::kPNG: return 0;
    default: return size_t{f.stride} * f.height;
  }
}

}  // namespace dfgap::camera
