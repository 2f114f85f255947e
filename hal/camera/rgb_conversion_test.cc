#include "hal/camera/rgb_conversion.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace dfgap::camera {
namespace {

// Eight flat bars (the 75% colour bars) as the oracle image.
const uint8_t kBars[8][3] = {{191, 191, 191}, {191, 191, 0}, {0, 191, 191}, {0, 191, 0},
                             {191, 0, 191},   {191, 0, 0},   {0, 0, 191},   {0, 0, 0}};
constexpr uint32_t W = 64, H = 16;

uint8_t bar(uint32_t x, int c) { return kBars[x * 8 / W][c]; }

// BT.601 limited range, written out here (not OpenCV's) so the conversion has an independent oracle.
void yuv_of(uint32_t x, double& y, double& u, double& v) {
  const double r = bar(x, 0), g = bar(x, 1), b = bar(x, 2);
  y = 16 + 0.257 * r + 0.504 * g + 0.098 * b;
  u = 128 - 0.148 * r - 0.291 * g + 0.439 * b;
  v = 128 + 0.439 * r - 0.368 * g - 0.071 * b;
}
uint8_t u8(double v) { return static_cast<uint8_t>(std::lround(std::clamp(v, 0.0, 255.0))); }

Frame frame_of(std::vector<uint8_t>& bytes, PixelFormat pf, uint32_t stride) {
  Frame f;
  f.format = packed_format(W, H, pf);
  if (stride) {
    f.format.stride = stride;
    f.format.bytes = image_bytes(f.format);
  }
  f.data = bytes;
  return f;
}

int max_error(const std::vector<uint8_t>& rgb) {
  int worst = 0;
  for (uint32_t y = 0; y < H; ++y)
    for (uint32_t x = 0; x < W; ++x)
      for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(int(rgb[(y * W + x) * 3 + c]) - int(bar(x, c))));
  return worst;
}

class Conversion : public ::testing::Test {
 protected:
  void SetUp() override {
    auto c = RgbConverter::create();
    ASSERT_TRUE(c.ok());
    converter = std::move(*c);
  }
  std::unique_ptr<RgbConverter> converter;
  std::vector<uint8_t> rgb = std::vector<uint8_t>(W * H * 3);
};

TEST_F(Conversion, PackedYuv422BothOrdersWithPaddedStride) {
  for (PixelFormat pf : {PixelFormat::kYUYV, PixelFormat::kUYVY}) {
    const uint32_t stride = W * 2 + 16;
    std::vector<uint8_t> bytes(stride * H, 0xee);
    for (uint32_t y = 0; y < H; ++y)
      for (uint32_t x = 0; x < W; x += 2) {
        double y0, u, v, y1, u1, v1;
        yuv_of(x, y0, u, v);
        yuv_of(x + 1, y1, u1, v1);
        uint8_t* p = &bytes[y * stride + x * 2];
        const uint8_t q[4] = {u8(y0), u8(u), u8(y1), u8(v)};
        if (pf == PixelFormat::kYUYV) std::copy(q, q + 4, p);
        else {
          p[0] = q[1], p[1] = q[0], p[2] = q[3], p[3] = q[2];
        }
      }
    ASSERT_TRUE(converter->convert(frame_of(bytes, pf, stride), rgb).ok());
    EXPECT_LE(max_error(rgb), 3) << name_of(pf);
  }
}

TEST_F(Conversion, Nv12PackedAndPadded) {
  for (uint32_t stride : {W, W + 32}) {
    std::vector<uint8_t> bytes(stride * H * 3 / 2, 0xee);
    for (uint32_t y = 0; y < H; ++y)
      for (uint32_t x = 0; x < W; ++x) {
        double yy, u, v;
        yuv_of(x, yy, u, v);
        bytes[y * stride + x] = u8(yy);
        if (y % 2 == 0 && x % 2 == 0) {
          bytes[stride * H + (y / 2) * stride + x] = u8(u);
          bytes[stride * H + (y / 2) * stride + x + 1] = u8(v);
        }
      }
    ASSERT_TRUE(converter->convert(frame_of(bytes, PixelFormat::kNV12, stride), rgb).ok());
    EXPECT_LE(max_error(rgb), 3) << "stride " << stride;
  }
}

TEST_F(Conversion, Rgb24AndBgr24Exact) {
  std::vector<uint8_t> rgb24(W * H * 3), bgr24(W * H * 3);
  for (uint32_t i = 0; i < W * H; ++i)
    for (int c = 0; c < 3; ++c) {
      rgb24[i * 3 + c] = bar(i % W, c);
      bgr24[i * 3 + c] = bar(i % W, 2 - c);
    }
  ASSERT_TRUE(converter->convert(frame_of(rgb24, PixelFormat::kRGB24, 0), rgb).ok());
  EXPECT_EQ(max_error(rgb), 0);
  std::fill(rgb.begin(), rgb.end(), 0);
  ASSERT_TRUE(converter->convert(frame_of(bgr24, PixelFormat::kBGR24, 0), rgb).ok());
  EXPECT_EQ(max_error(rgb), 0);
}

cv::Mat bars_bgr(uint32_t w, uint32_t h) {
  cv::Mat m(static_cast<int>(h), static_cast<int>(w), CV_8UC3);
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) m.at<cv::Vec3b>(static_cast<int>(y), static_cast<int>(x))[c] = bar(x * W / w, 2 - c);
  return m;
}

TEST_F(Conversion, MjpegThroughTurboJpeg) {
  std::vector<uint8_t> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", bars_bgr(W, H), jpeg, {cv::IMWRITE_JPEG_QUALITY, 98}));
  Frame f = frame_of(jpeg, PixelFormat::kMJPEG, 0);
  ASSERT_TRUE(converter->convert(f, rgb).ok());
  double sum = 0;
  for (uint32_t y = 0; y < H; ++y)
    for (uint32_t x = 0; x < W; ++x)
      for (int c = 0; c < 3; ++c) sum += std::abs(int(rgb[(y * W + x) * 3 + c]) - int(bar(x, c)));
  EXPECT_LT(sum / (W * H * 3), 6.0);  // lossy, chroma subsampled across the bar edges
  // The pixel in the middle of the red bar.
  EXPECT_NEAR(rgb[(8 * W + 44) * 3 + 0], 191, 12);
  EXPECT_NEAR(rgb[(8 * W + 44) * 3 + 1], 0, 12);

  std::vector<uint8_t> other;
  ASSERT_TRUE(cv::imencode(".jpg", bars_bgr(32, 16), other));
  Status s = converter->convert(frame_of(other, PixelFormat::kMJPEG, 0), rgb);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("JPEG is 32x16"), std::string::npos) << s.error().message;
  std::vector<uint8_t> junk(500, 0x42);
  EXPECT_FALSE(converter->convert(frame_of(junk, PixelFormat::kMJPEG, 0), rgb).ok());
}

TEST_F(Conversion, PngExactAndWrongSizeRejected) {
  std::vector<uint8_t> png;
  ASSERT_TRUE(cv::imencode(".png", bars_bgr(W, H), png));
  ASSERT_TRUE(converter->convert(frame_of(png, PixelFormat::kPNG, 0), rgb).ok());
  EXPECT_EQ(max_error(rgb), 0);
  ASSERT_TRUE(cv::imencode(".png", bars_bgr(W, H + 2), png));
  Status s = converter->convert(frame_of(png, PixelFormat::kPNG, 0), rgb);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("PNG is 64x18"), std::string::npos) << s.error().message;
}

// Found by the recording fuzzer: a PNG frame went to cv::imdecode, which decodes by the bytes,
// not the label: a JPEG (or JPEG 2000, TIFF, or anything GDAL reads, through a file in /tmp)
// recorded as PNG was converted. Only PNG bytes are taken now.
TEST_F(Conversion, APngFrameMustHoldAPng) {
  std::vector<uint8_t> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", bars_bgr(W, H), jpeg));
  Status s = converter->convert(frame_of(jpeg, PixelFormat::kPNG, 0), rgb);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("not a PNG"), std::string::npos) << s.error().message;
  std::vector<uint8_t> tiff;
  ASSERT_TRUE(cv::imencode(".tiff", bars_bgr(W, H), tiff));
  EXPECT_FALSE(converter->convert(frame_of(tiff, PixelFormat::kPNG, 0), rgb).ok());
  std::vector<uint8_t> short_frame = {0x89, 'P', 'N', 'G'};
  EXPECT_FALSE(converter->convert(frame_of(short_frame, PixelFormat::kPNG, 0), rgb).ok());
}

TEST_F(Conversion, ShortFrameAndShortBufferAreErrors) {
  std::vector<uint8_t> bytes(W * H);  // half a YUYV frame
  Status s = converter->convert(frame_of(bytes, PixelFormat::kYUYV, 0), rgb);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("bytes"), std::string::npos);
  std::vector<uint8_t> full(W * H * 2);
  std::vector<uint8_t> small(10);
  EXPECT_FALSE(converter->convert(frame_of(full, PixelFormat::kYUYV, 0), small).ok());
}

// A geometry OpenCV cannot take (it would read past the frame with stride 0, or throw) is an
// error from convert, never an exception or a read out of bounds.
TEST_F(Conversion, LayoutsTheConversionCannotTakeAreErrors) {
  std::vector<uint8_t> bytes(W * H * 3);
  struct Case {
    PixelFormat pf;
    uint32_t width, height, stride;
    const char* message;
  };
  const Case cases[] = {
      {PixelFormat::kYUYV, W, H, 0, "stride 0 is shorter than a line (128 bytes)"},
      {PixelFormat::kUYVY, W, H, W, "stride 64 is shorter than a line (128 bytes)"},
      {PixelFormat::kNV12, W, H, 0, "stride 0 is shorter than a line (64 bytes)"},
      {PixelFormat::kRGB24, W, H, W * 3 - 1, "stride 191 is shorter than a line (192 bytes)"},
      {PixelFormat::kBGR24, W, H, 0, "stride 0 is shorter than a line (192 bytes)"},
      {PixelFormat::kYUYV, W - 1, H, W * 2, "63x16 YUYV: the width must be even"},
      {PixelFormat::kNV12, W, H - 1, W, "64x15 NV12: the height must be even"},
  };
  for (const Case& c : cases) {
    Frame f;
    f.format = FrameFormat{c.width, c.height, c.pf, c.stride, 0};
    f.data = bytes;
    Status s;
    EXPECT_NO_THROW(s = converter->convert(f, rgb));
    ASSERT_FALSE(s.ok()) << c.message;
    EXPECT_NE(s.error().message.find(c.message), std::string::npos) << s.error().message;
  }
}

}  // namespace
}  // namespace dfgap::camera
