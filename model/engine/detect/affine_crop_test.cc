#include "model/engine/detect/affine_crop.h"

#include <cstdint>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace dfgap::engine::detect {
namespace {

// Bit for bit cv::warpAffine (the call crop.py makes) on random images, scales from 0.1 (a small
// part blown up) to 4 (a large part shrunk), crops inside, across and wholly outside the image,
// 1 and 3 channels.
TEST(DetectAffineCrop, MatchesOpenCvWarpAffineExactly) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> scale(0.1, 4.0), unit(0.0, 1.0);
  int cases = 0, differing = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int h = 20 + static_cast<int>(rng() % 300), w = 20 + static_cast<int>(rng() % 300);
    const int channels = trial % 2 ? 3 : 1;
    const int size = trial % 5 ? 112 : 1 + static_cast<int>(rng() % 60);
    std::vector<uint8_t> src(size_t(h) * w * channels);
    for (uint8_t& v : src) v = static_cast<uint8_t>(rng());
    if (trial % 7 == 0)  // a binary mask as the crop warps it (0 / 255)
      for (uint8_t& v : src) v = v > 128 ? 255 : 0;
    const double s = trial % 11 ? scale(rng) : 1.0;
    // the crop's top-left sample anywhere from well left of / above the image to past its end
    const double ou = (unit(rng) * 1.6 - 0.3) * w - 0.2 * s * size, ov = (unit(rng) * 1.6 - 0.3) * h - 0.2 * s * size;
    std::vector<uint8_t> got(size_t(size) * size * channels), want(got.size());
    affine_crop(src.data(), h, w, channels, s, ou, ov, size, got.data());
    const cv::Mat in(h, w, CV_8UC(channels), src.data());
    cv::Mat out(size, size, CV_8UC(channels), want.data());
    cv::warpAffine(in, out, cv::Matx23d(s, 0.0, ou, 0.0, s, ov), out.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                   cv::BORDER_CONSTANT, cv::Scalar());
    size_t bad = 0;
    for (size_t i = 0; i < got.size(); ++i) bad += got[i] != want[i];
    EXPECT_EQ(bad, 0u) << "trial " << trial << ": " << h << "x" << w << "x" << channels << " s " << s << " ou " << ou
                       << " ov " << ov << " size " << size;
    ++cases;
    differing += bad != 0;
  }
  EXPECT_EQ(differing, 0) << "of " << cases;
}

// Every one of the 32 x 32 weight-table entries (OpenCV's table has its own rounding and sum
// correction): a scale of 33/32 walks the sub-pixel phase through all 32 steps along both axes,
// on images whose neighbouring pixels differ most (0 / 255 patterns) and on random ones.
TEST(DetectAffineCrop, EveryWeightEntryMatchesOpenCv) {
  std::mt19937 rng(11);
  const int h = 150, w = 150, size = 112;
  int differing = 0;
  for (int pattern = 0; pattern < 4; ++pattern)
    for (int phase = 0; phase < 8; ++phase) {
      std::vector<uint8_t> src(size_t(h) * w * 3);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          for (int c = 0; c < 3; ++c) {
            const bool on = pattern == 0 ? (x + y) % 2 : pattern == 1 ? x % 2 : pattern == 2 ? y % 3 == 0 : rng() % 2;
            src[(size_t(y) * w + x) * 3 + c] = pattern == 3 && c == 2 ? static_cast<uint8_t>(rng()) : (on ? 255 : 0);
          }
      const double s = 33.0 / 32.0, ou = phase / 8.0 - 2.3, ov = phase / 16.0 + 0.7;
      std::vector<uint8_t> got(size_t(size) * size * 3), want(got.size());
      affine_crop(src.data(), h, w, 3, s, ou, ov, size, got.data());
      const cv::Mat in(h, w, CV_8UC3, src.data());
      cv::Mat out(size, size, CV_8UC3, want.data());
      cv::warpAffine(in, out, cv::Matx23d(s, 0.0, ou, 0.0, s, ov), out.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                     cv::BORDER_CONSTANT, cv::Scalar());
      size_t bad = 0;
      for (size_t i = 0; i < got.size(); ++i) bad += got[i] != want[i];
      EXPECT_EQ(bad, 0u) << "pattern " << pattern << " phase " << phase;
      differing += bad != 0;
    }
  EXPECT_EQ(differing, 0);
}

}  // namespace
}  // namespace dfgap::engine::detect
