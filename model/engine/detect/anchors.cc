#include "model/engine/detect/anchors.h"

#include <cmath>

namespace dfgap::engine::detect {

// AnchorGenerator.generate_anchors: h = sqrt(ratio), w = 1 / h, each times the size, halved
// and rounded half to even (torch.round) in float32, the default rounding mode nearbyint uses.
int cell_anchors(std::span<const float> sizes, std::span<const float> ratios, std::span<Box> out) {
  const size_t n = sizes.size() * ratios.size();
  if (out.size() < n) return 0;
  size_t i = 0;
  for (float ratio : ratios) {
    const float h_ratio = std::sqrt(ratio);
    const float w_ratio = 1.0f / h_ratio;
    for (float size : sizes) {
      const float ws = w_ratio * size;
      const float hs = h_ratio * size;
      out[i++] = Box{std::nearbyint(-ws / 2.0f), std::nearbyint(-hs / 2.0f),
                     std::nearbyint(ws / 2.0f), std::nearbyint(hs / 2.0f)};
    }
  }
  return static_cast<int>(n);
}

int grid_anchors(std::span<const Box> cell, int grid_h, int grid_w, int stride_h, int stride_w,
                 std::span<Box> out) {
  const size_t n = static_cast<size_t>(grid_h) * static_cast<size_t>(grid_w) * cell.size();
  if (grid_h < 0 || grid_w < 0 || out.size() < n) return 0;
  size_t i = 0;
  for (int y = 0; y < grid_h; ++y) {
    const auto sy = static_cast<float>(y * stride_h);
    for (int x = 0; x < grid_w; ++x) {
      const auto sx = static_cast<float>(x * stride_w);
      for (const Box& c : cell) out[i++] = Box{sx + c.x1, sy + c.y1, sx + c.x2, sy + c.y2};
    }
  }
  return static_cast<int>(n);
}

}  // namespace dfgap::engine::detect
