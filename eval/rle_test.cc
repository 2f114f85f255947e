#include "eval/rle.h"

#include <gtest/gtest.h>

namespace dfgap {
namespace {

TEST(Rle, EncodesRowMajorStartingWithZeros) {
  // 0 1 1 0
  // 0 0 1 1
  // 1 0 0 0
  // Row-major: 0 | 1 1 | 0 0 0 | 1 1 1 | 0 0 0  ->  counts 1, 2, 3, 3, 3 (sum 12 = 3*4).
  cv::Mat m = (cv::Mat_<uint8_t>(3, 4) << 0, 1, 1, 0, 0, 0, 1, 1, 1, 0, 0, 0);
  const Rle r = rle_encode(m);
  EXPECT_EQ(r.height, 3);
  EXPECT_EQ(r.width, 4);
  EXPECT_EQ(r.counts, (std::vector<int64_t>{1, 2, 3, 3, 3}));
  EXPECT_EQ(rle_area(r), 5);
  auto back = rle_decode(r);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(cv::countNonZero(*back != m), 0);
}

TEST(Rle, ForegroundFirstPixelGivesAnEmptyLeadingRun) {
  cv::Mat m = (cv::Mat_<uint8_t>(1, 3) << 255, 0, 7);  // any nonzero is foreground
  EXPECT_EQ(rle_encode(m).counts, (std::vector<int64_t>{0, 1, 1, 1}));
  auto back = rle_decode(rle_encode(m));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->at<uint8_t>(0, 0), 1);
  EXPECT_EQ(back->at<uint8_t>(0, 1), 0);
  EXPECT_EQ(back->at<uint8_t>(0, 2), 1);
}

TEST(Rle, RoundTripsAnEmptyMaskAndARandomOne) {
  EXPECT_EQ(rle_encode(cv::Mat::zeros(5, 6, CV_8U)).counts, (std::vector<int64_t>{30}));
  cv::Mat m(37, 23, CV_8U);
  cv::RNG rng(7);
  rng.fill(m, cv::RNG::UNIFORM, 0, 2);
  auto back = rle_decode(rle_encode(m));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(cv::countNonZero(*back != m), 0);
}

TEST(Rle, CountsNotSummingToTheSizeAreAnError) {
  auto r = rle_decode(Rle{2, 3, {1, 2, 2}}, "parts[0].mask");  // 5 != 2*3
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("parts[0].mask.counts"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("sum to 5, expected H*W = 2*3 = 6"), std::string::npos)
      << r.error().message;
  EXPECT_FALSE(rle_decode(Rle{2, 3, {7, -1}}).ok());  // sums to 6 but a run is negative
  EXPECT_FALSE(rle_decode(Rle{0, 3, {}}).ok());
}

}  // namespace
}  // namespace dfgap
