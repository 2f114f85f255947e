#include "eval/rle.h"

#include <algorithm>

namespace dfgap {

Rle rle_encode(const cv::Mat& mask) {
  CV_Assert(mask.type() == CV_8UC1);
  Rle r{mask.rows, mask.cols, {}};
  uint8_t current = 0;
  int64_t run = 0;
  for (int y = 0; y < mask.rows; ++y) {
    const uint8_t* row = mask.ptr<uint8_t>(y);
    for (int x = 0; x < mask.cols; ++x) {
      const uint8_t v = row[x] != 0 ? 1 : 0;
      if (v != current) {
        r.counts.push_back(run);
        run = 0;
        current = v;
      }
      ++run;
    }
  }
  r.counts.push_back(run);
  return r;
}

Status rle_check(const Rle& rle, const std::string& what) {
  if (rle.height <= 0 || rle.width <= 0 || rle.height > 16384 || rle.width > 16384)
    return Error{what + ".size: [" + std::to_string(rle.height) + ", " + std::to_string(rle.width) +
                 "] is out of range (1-16384)"};
  const int64_t total = static_cast<int64_t>(rle.height) * rle.width;
  int64_t sum = 0;
  for (size_t i = 0; i < rle.counts.size(); ++i) {
    if (rle.counts[i] < 0 || rle.counts[i] > total)
      return Error{what + ".counts[" + std::to_string(i) + "]: " + std::to_string(rle.counts[i]) +
                   " is out of range"};
    sum += rle.counts[i];
  }
  if (sum != total)
    return Error{what + ".counts: sum to " + std::to_string(sum) + ", expected H*W = " +
                 std::to_string(rle.height) + "*" + std::to_string(rle.width) + " = " + std::to_string(total)};
  return Status::Ok();
}

Result<cv::Mat> rle_decode(const Rle& rle, const std::string& what) {
  if (auto s = rle_check(rle, what); !s) return s.error();
  cv::Mat m(rle.height, rle.width, CV_8UC1, cv::Scalar(0));
  uint8_t* p = m.ptr<uint8_t>(0);  // freshly allocated, so continuous
  int64_t pos = 0;
  for (size_t i = 0; i < rle.counts.size(); ++i) {
    if (i % 2 == 1) std::fill(p + pos, p + pos + rle.counts[i], uint8_t{1});
    pos += rle.counts[i];
  }
  return m;
}

int64_t rle_area(const Rle& rle) {
  int64_t a = 0;
  for (size_t i = 1; i < rle.counts.size(); i += 2) a += rle.counts[i];
  return a;
}

}  // namespace dfgap
