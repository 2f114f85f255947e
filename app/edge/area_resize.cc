#include "app/edge/area_resize.h"

#include <algorithm>
#include <cfloat>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace dfgap::edge {

// Each destination cell [d * scale, (d + 1) * scale) takes the source cells it overlaps, each
// weighted by its overlapped fraction of the cell (the partial first and last ones included when
// they overlap by more than 1e-3), as OpenCV's area tables do.
std::vector<AreaResizer::Tap> AreaResizer::taps(int src_size, int dst_size, int channels, double scale) {
  std::vector<Tap> t;
  for (int d = 0; d < dst_size; ++d) {
    const double begin = d * scale, end = begin + scale;
    const double cell = std::min(scale, src_size - begin);
    const int last = std::min(int(std::floor(end)), src_size - 1);
    const int first = std::min(int(std::ceil(begin)), last);
    if (first - begin > 1e-3) t.push_back({d * channels, (first - 1) * channels, float((first - begin) / cell)});
    for (int s = first; s < last; ++s) t.push_back({d * channels, s * channels, float(1.0 / cell)});
    if (end - last > 1e-3)
      t.push_back({d * channels, last * channels, float(std::min(std::min(end - last, 1.0), cell) / cell)});
  }
  return t;
}

AreaResizer::AreaResizer(int src_width, int src_height, int dst_width, int dst_height)
    : sw_(src_width), sh_(src_height), dw_(dst_width), dh_(dst_height) {
  const double sx = 1.0 / (double(dst_width) / src_width), sy = 1.0 / (double(dst_height) / src_height);
  const bool integer = std::abs(sx - std::round(sx)) < DBL_EPSILON && std::abs(sy - std::round(sy)) < DBL_EPSILON;
  general_ = sx >= 1 && sy >= 1 && !integer;
  if (!general_) return;
  x_ = taps(src_width, dst_width, 3, sx);
  y_ = taps(src_height, dst_height, 1, sy);
  row_.assign(size_t(dst_width) * 3, 0.f);
  acc_.assign(size_t(dst_width) * 3, 0.f);
}

void AreaResizer::resize(std::span<const uint8_t> src, std::span<uint8_t> dst) {
  if (!general_) {
    // const_cast: cv::Mat has no read-only view; resize only reads its source.
    const cv::Mat s(sh_, sw_, CV_8UC3, const_cast<uint8_t*>(src.data()));
    cv::Mat d(dh_, dw_, CV_8UC3, dst.data());
    cv::resize(s, d, d.size(), 0, 0, cv::INTER_AREA);
    return;
  }
  const size_t width = size_t(dw_) * 3;
  const auto store = [&](int row) {
    uint8_t* out = dst.data() + size_t(row) * width;
    for (size_t i = 0; i < width; ++i) out[i] = cv::saturate_cast<uint8_t>(acc_[i]);
  };
  std::fill(acc_.begin(), acc_.end(), 0.f);
  int current = y_.empty() ? 0 : y_[0].dst;
  for (const Tap& ty : y_) {
    const uint8_t* s = src.data() + size_t(ty.src) * size_t(sw_) * 3;
    std::fill(row_.begin(), row_.end(), 0.f);
    for (const Tap& tx : x_) {
      float* r = row_.data() + tx.dst;
      const uint8_t* p = s + tx.src;
      // Three separate sums, each rounded to float: OpenCV's order, not a fused one.
      const float r0 = r[0] + float(p[0]) * tx.weight;
      const float r1 = r[1] + float(p[1]) * tx.weight;
      const float r2 = r[2] + float(p[2]) * tx.weight;
      r[0] = r0;
      r[1] = r1;
      r[2] = r2;
    }
    if (ty.dst != current) {
      store(current);
      for (size_t i = 0; i < width; ++i) acc_[i] = ty.weight * row_[i];
      current = ty.dst;
    } else {
      for (size_t i = 0; i < width; ++i) acc_[i] += ty.weight * row_[i];
    }
  }
  store(current);
}

}  // namespace dfgap::edge
