#pragma once
// predict.py's preprocessing resize, cv::resize(INTER_AREA) on 8-bit RGB, without its per-call
// heap buffers (its area tables and row sums: 4 heap calls per call, which the loop cannot
// have). The tables are made once for a fixed source and destination size; resize() then
// computes what OpenCV's general area path computes, in the same float operations in the same
// order, so the result is bit-identical (area_resize_test.cc checks it against cv::resize).
//
// OpenCV's area path applies when the source is at least as large as the destination on both
// axes and the scale is not an integer on both (integer scales take its "area fast" path);
// for the other cases this class calls cv::resize itself (which allocates), and says so.
#include <cstdint>
#include <span>
#include <vector>

namespace dfgap::edge {

class AreaResizer {
 public:
  AreaResizer(int src_width, int src_height, int dst_width, int dst_height);
  // false: the sizes take another OpenCV path, and resize() calls cv::resize.
  bool allocation_free() const { return general_; }
  // src: src_height rows of src_width * 3 bytes; dst: dst_height rows of dst_width * 3.
  void resize(std::span<const uint8_t> src, std::span<uint8_t> dst);

 private:
  struct Tap {
    int dst;     // destination index (pixel * 3 for x, row for y)
    int src;     // source index (pixel * 3 for x, row for y)
    float weight;
  };
  static std::vector<Tap> taps(int src_size, int dst_size, int channels, double scale);

  int sw_, sh_, dw_, dh_;
  bool general_ = false;
  std::vector<Tap> x_, y_;
  std::vector<float> row_, acc_;  // one source row filtered along x, the destination row's sum
};

}  // namespace dfgap::edge
