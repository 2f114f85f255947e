#include "app/edge/area_resize.h"

#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace dfgap::edge {
namespace {

// Bytes that differ between ours and cv::resize(INTER_AREA) of the same image.
long differing(const cv::Mat& rgb, int dw, int dh) {
  cv::Mat ref;
  cv::resize(rgb, ref, cv::Size(dw, dh), 0, 0, cv::INTER_AREA);
  cv::Mat ours(dh, dw, CV_8UC3);
  AreaResizer r(rgb.cols, rgb.rows, dw, dh);
  r.resize(std::span<const uint8_t>(rgb.data, rgb.total() * 3), std::span<uint8_t>(ours.data, ours.total() * 3));
  cv::Mat diff;
  cv::absdiff(ref.reshape(1), ours.reshape(1), diff);
  return cv::countNonZero(diff);
}

TEST(AreaResize, FixtureViewsMatchOpenCvExactly) {
  const char* root = std::getenv("DFGAP_SOURCE_DIR");
  const std::filesystem::path dir = std::filesystem::path(root ? root : ".") / "tests/fixtures/tiny/test-seen/rgb";
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    cv::Mat rgb;
    cv::cvtColor(cv::imread(e.path().string(), cv::IMREAD_COLOR), rgb, cv::COLOR_BGR2RGB);
    ASSERT_FALSE(rgb.empty());
    EXPECT_TRUE(AreaResizer(rgb.cols, rgb.rows, 256, 256).allocation_free());
    EXPECT_EQ(differing(rgb, 256, 256), 0) << e.path();
    ++n;
  }
  EXPECT_EQ(n, 2);
}

// Camera sizes the service meets, to the edge model's 256 and the paper's sizes.
TEST(AreaResize, RandomImagesOfManySizesMatchOpenCvExactly) {
  const int sizes[][4] = {{640, 480, 256, 256}, {648, 480, 256, 256}, {1280, 720, 256, 256}, {320, 320, 224, 224},
                          {800, 800, 512, 512}, {333, 257, 256, 256}, {1920, 1080, 800, 800}};
  for (const auto& s : sizes) {
    cv::Mat rgb(s[1], s[0], CV_8UC3);
    cv::randu(rgb, 0, 256);
    EXPECT_TRUE(AreaResizer(s[0], s[1], s[2], s[3]).allocation_free());
    EXPECT_EQ(differing(rgb, s[2], s[3]), 0) << s[0] << "x" << s[1] << " -> " << s[2] << "x" << s[3];
  }
}

// Integer scales and upscaling take other OpenCV paths: delegated, still equal.
TEST(AreaResize, OtherPathsDelegateToOpenCv) {
  cv::Mat rgb(512, 512, CV_8UC3);
  cv::randu(rgb, 0, 256);
  EXPECT_FALSE(AreaResizer(512, 512, 256, 256).allocation_free());
  EXPECT_EQ(differing(rgb, 256, 256), 0);
  cv::Mat small(200, 200, CV_8UC3);
  cv::randu(small, 0, 256);
  EXPECT_FALSE(AreaResizer(200, 200, 256, 256).allocation_free());
  EXPECT_EQ(differing(small, 256, 256), 0);
}

}  // namespace
}  // namespace dfgap::edge
