#include "hal/camera/rgb_conversion.h"

#include <turbojpeg.h>

#include <cstring>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace dfgap::camera {
namespace {

std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

}  // namespace

Result<std::unique_ptr<RgbConverter>> RgbConverter::create() {
  std::unique_ptr<RgbConverter> c(new RgbConverter());
  c->jpeg_ = tjInitDecompress();
  if (!c->jpeg_) return Error{std::string("TurboJPEG: ") + tjGetErrorStr2(nullptr)};
  return c;
}

RgbConverter::~RgbConverter() {
  if (jpeg_) tjDestroy(static_cast<tjhandle>(jpeg_));
}

Status RgbConverter::convert(const Frame& frame, std::span<uint8_t> rgb) {
  const FrameFormat& f = frame.format;
  const int w = static_cast<int>(f.width), h = static_cast<int>(f.height);
  if (rgb.size() < rgb_bytes(f))
    return Error{"RGB buffer of " + std::to_string(rgb.size()) + " bytes for a " + size_text(w, h) + " frame"};
  // OpenCV would read past the frame or throw on these; a frame loop must get an error instead.
  if (Status s = check_layout(f); !s) return Error{"frame " + std::to_string(frame.sequence) + ": " + s.error().message};
  if (!is_compressed(f.pixel_format) && frame.data.size() < image_bytes(f))
    return Error{"frame " + std::to_string(frame.sequence) + ": " + std::to_string(frame.data.size()) +
                 " bytes, a " + size_text(w, h) + " " + std::string(name_of(f.pixel_format)) + " image has " +
                 std::to_string(image_bytes(f))};
  cv::Mat out(h, w, CV_8UC3, rgb.data());
  auto* src = const_cast<uint8_t*>(frame.data.data());  // OpenCV's headers take non-const data; nothing writes
  switch (f.pixel_format) {
    case PixelFormat::kYUYV:
      cv::cvtColor(cv::Mat(h, w, CV_8UC2, src, f.stride), out, cv::COLOR_YUV2RGB_YUYV);
      break;
    case PixelFormat::kUYVY:
      cv::cvtColor(cv::Mat(h, w, CV_8UC2, src, f.stride), out, cv::COLOR_YUV2RGB_UYVY);
      break;
    case PixelFormat::kNV12:
      if (f.stride != f.width) {
        // OpenCV wants one plane of 3/2 height with the width as stride: two-plane form.
        cv::cvtColorTwoPlane(cv::Mat(h, w, CV_8UC1, src, f.stride),
                             cv::Mat(h / 2, w / 2, CV_8UC2, src + size_t{f.stride} * f.height, f.stride), out,
                             cv::COLOR_YUV2RGB_NV12);
      } else {
        cv::cvtColor(cv::Mat(h + h / 2, w, CV_8UC1, src), out, cv::COLOR_YUV2RGB_NV12);
      }
      break;
    case PixelFormat::kRGB24:
      cv::Mat(h, w, CV_8UC3, src, f.stride).copyTo(out);
      break;
    case PixelFormat::kBGR24:
      cv::cvtColor(cv::Mat(h, w, CV_8UC3, src, f.stride), out, cv::COLOR_BGR2RGB);
      break;
    case PixelFormat::kMJPEG: {
      auto* tj = static_cast<tjhandle>(jpeg_);
      int jw = 0, jh = 0, subsamp = 0, colorspace = 0;
      if (tjDecompressHeader3(tj, frame.data.data(), static_cast<unsigned long>(frame.data.size()), &jw, &jh, &subsamp,
                              &colorspace) != 0)
        return Error{"frame " + std::to_string(frame.sequence) + ": not a JPEG: " + tjGetErrorStr2(tj)};
      if (jw != w || jh != h)
        return Error{"frame " + std::to_string(frame.sequence) + ": JPEG is " + size_text(jw, jh) + ", the stream's " +
                     size_text(w, h)};
      if (tjDecompress2(tj, frame.data.data(), static_cast<unsigned long>(frame.data.size()), rgb.data(), w, w * 3, h,
                        TJPF_RGB, 0) != 0 &&
          tjGetErrorCode(tj) == TJERR_FATAL)
        return Error{"frame " + std::to_string(frame.sequence) + ": JPEG decode: " + tjGetErrorStr2(tj)};
      break;
    }
    case PixelFormat::kPNG: {
      // cv::imdecode takes whatever format the bytes look like (JPEG 2000, TIFF, and GDAL, which
      // copies them to a file in /tmp first): a frame said to be PNG must start as one.
      static constexpr uint8_t kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
      if (frame.data.size() < sizeof kPngSignature ||
          std::memcmp(frame.data.data(), kPngSignature, sizeof kPngSignature) != 0)
        return Error{"frame " + std::to_string(frame.sequence) + ": not a PNG (no PNG signature)"};
      // A failed decode leaves a given output untouched: decode into a fresh matrix, check, copy.
      const cv::Mat decoded = cv::imdecode(cv::Mat(1, static_cast<int>(frame.data.size()), CV_8UC1, src), cv::IMREAD_COLOR);
      if (decoded.empty()) return Error{"frame " + std::to_string(frame.sequence) + ": not a decodable PNG"};
      if (decoded.cols != w || decoded.rows != h)
        return Error{"frame " + std::to_string(frame.sequence) + ": PNG is " + size_text(decoded.cols, decoded.rows) +
                     ", the stream's " + size_text(w, h)};
      cv::cvtColor(decoded, out, cv::COLOR_BGR2RGB);
      break;
    }
  }
  return Status::Ok();
}

}  // namespace dfgap::camera
