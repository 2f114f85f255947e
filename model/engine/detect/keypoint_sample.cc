#include "model/engine/detect/keypoint_sample.h"

#include <cmath>
#include <cstddef>

namespace dfgap::engine::detect {

namespace {

// GridSamplerKernel's ComputeLocation for align_corners=False, zeros padding: the grid value
// g in [-1, 1] to (g + 1) * size / 2 - 0.5, no clipping.
float unnormalize(float p, int size) {
  const float g = p * 2.0f - 1.0f;
  return (g + 1.0f) * (static_cast<float>(size) / 2.0f) - 0.5f;
}

}  // namespace

void sample_map(const float* map, int h, int w, int c, const float* points, int n, float* out) {
  const auto cc = static_cast<size_t>(c);
  for (int i = 0; i < n; ++i) {
    const float x = unnormalize(points[2 * i], w);
    const float y = unnormalize(points[2 * i + 1], h);
    const float x_w = std::floor(x), y_n = std::floor(y);
    const float we = x - x_w, ea = 1.0f - we, no = y - y_n, so = 1.0f - no;
    const float weight[4] = {so * ea, so * we, no * ea, no * we};  // nw, ne, sw, se
    const int xs[4] = {static_cast<int>(x_w), static_cast<int>(x_w) + 1, static_cast<int>(x_w),
                       static_cast<int>(x_w) + 1};
    const int ys[4] = {static_cast<int>(y_n), static_cast<int>(y_n), static_cast<int>(y_n) + 1,
                       static_cast<int>(y_n) + 1};
    const float* tap[4] = {nullptr, nullptr, nullptr, nullptr};
    for (int t = 0; t < 4; ++t)
      if (xs[t] >= 0 && xs[t] < w && ys[t] >= 0 && ys[t] < h)
        tap[t] = map + (static_cast<size_t>(ys[t]) * static_cast<size_t>(w) + static_cast<size_t>(xs[t])) * cc;
    float* o = out + static_cast<size_t>(i) * cc;
    for (size_t k = 0; k < cc; ++k) {
      float v[4];
      for (int t = 0; t < 4; ++t) v[t] = tap[t] ? tap[t][k] : 0.0f;
      o[k] = v[0] * weight[0] + v[1] * weight[1] + v[2] * weight[2] + v[3] * weight[3];
    }
  }
}

}  // namespace dfgap::engine::detect
