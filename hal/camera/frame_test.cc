#include "hal/camera/frame.h"

#include <gtest/gtest.h>

#include <linux/videodev2.h>

namespace dfgap::camera {
namespace {

TEST(FramePool, HandsOutEverySlotOnceThenNone) {
  FramePool pool(3, 100);
  EXPECT_EQ(pool.bytes(), 100u);
  const int a = pool.acquire(), b = pool.acquire(), c = pool.acquire();
  EXPECT_EQ(pool.acquire(), -1);
  EXPECT_NE(a, b);
  EXPECT_NE(b, c);
  EXPECT_NE(a, c);
  pool.release(b);
  EXPECT_EQ(pool.acquire(), b);
  pool.release(a);
  pool.release(c);
  EXPECT_EQ(pool.free_count(), 2u);
  EXPECT_EQ(pool.buffer(a).size(), 100u);
}

TEST(PixelFormat, FourccsAreV4l2s) {
  EXPECT_EQ(fourcc_of(PixelFormat::kYUYV), V4L2_PIX_FMT_YUYV);
  EXPECT_EQ(fourcc_of(PixelFormat::kNV12), V4L2_PIX_FMT_NV12);
  EXPECT_EQ(*format_from_fourcc(V4L2_PIX_FMT_RGB24), PixelFormat::kRGB24);
  EXPECT_EQ(*format_from_fourcc(V4L2_PIX_FMT_JPEG), PixelFormat::kMJPEG);
  EXPECT_FALSE(format_from_fourcc(V4L2_PIX_FMT_SGRBG8).ok());
  EXPECT_EQ(*format_from_name("UYVY"), PixelFormat::kUYVY);
  EXPECT_NE(format_from_name("YUV9").error().message.find("YUV9"), std::string::npos);
  EXPECT_EQ(fourcc_name(V4L2_PIX_FMT_MJPEG), "MJPG");
  EXPECT_EQ(fourcc_name(0x01020304), "0x01020304");
}

TEST(PixelFormat, PackedSizes) {
  EXPECT_EQ(packed_format(640, 480, PixelFormat::kYUYV).bytes, 640u * 480 * 2);
  EXPECT_EQ(packed_format(640, 480, PixelFormat::kNV12).bytes, 640u * 480 * 3 / 2);
  EXPECT_EQ(packed_format(640, 480, PixelFormat::kRGB24).stride, 640u * 3);
  EXPECT_EQ(image_bytes(packed_format(640, 480, PixelFormat::kMJPEG)), 0u);
  EXPECT_GE(packed_format(640, 480, PixelFormat::kMJPEG).bytes, 640u * 480 * 3);
}

}  // namespace
}  // namespace dfgap::camera
