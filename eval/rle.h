#pragma once
// Run-length encoded binary masks, the form predictions carry masks in: row-major, counts
// alternate runs of 0s and 1s starting with 0s (that first run may be empty), summing to H*W.
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "common/result.h"

namespace dfgap {

struct Rle {
  int height = 0;
  int width = 0;
  std::vector<int64_t> counts;
};

// mask: CV_8U, any nonzero pixel is foreground.
Rle rle_encode(const cv::Mat& mask);
// Checks the counts (non-negative, summing to H*W); `what` names the mask in the message.
Status rle_check(const Rle& rle, const std::string& what);
// A CV_8U mask of 0 and 1.
Result<cv::Mat> rle_decode(const Rle& rle, const std::string& what = "mask");
int64_t rle_area(const Rle& rle);

}  // namespace dfgap
