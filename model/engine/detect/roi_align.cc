#include "model/engine/detect/roi_align.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace dfgap::engine::detect {

namespace {

// One bilinear sample: the four taps' offsets (in pixels) and weights, or all weights zero
// outside [-1, size] (roi_align_kernel.cpp's pre_calc_for_bilinear_interpolate).
struct Tap {
  ptrdiff_t pos[4] = {0, 0, 0, 0};
  float w[4] = {0, 0, 0, 0};
};

Tap bilinear_tap(float y, float x, int height, int width) {
  Tap t;
  if (y < -1.0f || y > static_cast<float>(height) || x < -1.0f || x > static_cast<float>(width))
    return t;
  if (y <= 0) y = 0;
  if (x <= 0) x = 0;
  int y_low = static_cast<int>(y), x_low = static_cast<int>(x), y_high, x_high;
  if (y_low >= height - 1) {
    y_high = y_low = height - 1;
    y = static_cast<float>(y_low);
  } else {
    y_high = y_low + 1;
  }
  if (x_low >= width - 1) {
    x_high = x_low = width - 1;
    x = static_cast<float>(x_low);
  } else {
    x_high = x_low + 1;
  }
  const float ly = y - static_cast<float>(y_low), lx = x - static_cast<float>(x_low);
  const float hy = 1.0f - ly, hx = 1.0f - lx;
  t.w[0] = hy * hx;
  t.w[1] = hy * lx;
  t.w[2] = ly * hx;
  t.w[3] = ly * lx;
  t.pos[0] = static_cast<ptrdiff_t>(y_low) * width + x_low;
  t.pos[1] = static_cast<ptrdiff_t>(y_low) * width + x_high;
  t.pos[2] = static_cast<ptrdiff_t>(y_high) * width + x_low;
  t.pos[3] = static_cast<ptrdiff_t>(y_high) * width + x_high;
  return t;
}

}  // namespace

// roi_align_forward_kernel_impl with aligned = false, its float expressions in its order; each
// sample's taps are computed once and applied to all C channels of the NHWC pixel.
void roi_align(const FeatureMap& map, const Box& box, int pooled, int sampling_ratio,
               float* out) {
  const size_t c = static_cast<size_t>(map.channels);
  const float start_w = box.x1 * map.scale, start_h = box.y1 * map.scale;
  const float roi_w = std::max(box.x2 * map.scale - start_w, 1.0f);
  const float roi_h = std::max(box.y2 * map.scale - start_h, 1.0f);
  const float bin_h = roi_h / static_cast<float>(pooled);
  const float bin_w = roi_w / static_cast<float>(pooled);
  const int grid_h = sampling_ratio > 0 ? sampling_ratio
                                        : static_cast<int>(std::ceil(roi_h / static_cast<float>(pooled)));
  const int grid_w = sampling_ratio > 0 ? sampling_ratio
                                        : static_cast<int>(std::ceil(roi_w / static_cast<float>(pooled)));
  const auto count = static_cast<float>(std::max(grid_h * grid_w, 1));
  for (int ph = 0; ph < pooled; ++ph) {
    for (int pw = 0; pw < pooled; ++pw) {
      float* o = out + (static_cast<size_t>(ph) * static_cast<size_t>(pooled) +
                        static_cast<size_t>(pw)) * c;
      std::fill_n(o, c, 0.0f);
      for (int iy = 0; iy < grid_h; ++iy) {
        const float y = start_h + static_cast<float>(ph) * bin_h +
                        (static_cast<float>(iy) + .5f) * bin_h / static_cast<float>(grid_h);
        for (int ix = 0; ix < grid_w; ++ix) {
          const float x = start_w + static_cast<float>(pw) * bin_w +
                          (static_cast<float>(ix) + .5f) * bin_w / static_cast<float>(grid_w);
          const Tap t = bilinear_tap(y, x, map.height, map.width);
          const float* v1 = map.data + static_cast<size_t>(t.pos[0]) * c;
          const float* v2 = map.data + static_cast<size_t>(t.pos[1]) * c;
          const float* v3 = map.data + static_cast<size_t>(t.pos[2]) * c;
          const float* v4 = map.data + static_cast<size_t>(t.pos[3]) * c;
          for (size_t k = 0; k < c; ++k)
            o[k] += t.w[0] * v1[k] + t.w[1] * v2[k] + t.w[2] * v3[k] + t.w[3] * v4[k];
        }
      }
      for (size_t k = 0; k < c; ++k) o[k] /= count;
    }
  }
}

int roi_level(const Box& box, int k_min, int k_max) {
  const float s = std::sqrt(box_area(box));
  const float lvl = std::floor(4.0f + std::log2(s / 224.0f) + 1e-6f);
  const float clamped = std::clamp(lvl, static_cast<float>(k_min), static_cast<float>(k_max));
  return static_cast<int>(clamped) - k_min;
}

void multiscale_roi_align(std::span<const FeatureMap> levels, std::span<const Box> boxes,
                          int pooled, int sampling_ratio, float* out) {
  if (levels.empty()) return;
  const auto level_of = [](float scale) { return static_cast<int>(-std::round(std::log2(scale))); };
  const int k_min = level_of(levels.front().scale), k_max = level_of(levels.back().scale);
  const size_t per_box = static_cast<size_t>(pooled) * static_cast<size_t>(pooled) *
                         static_cast<size_t>(levels.front().channels);
  for (size_t i = 0; i < boxes.size(); ++i) {
    const int l = levels.size() == 1 ? 0 : roi_level(boxes[i], k_min, k_max);
    roi_align(levels[static_cast<size_t>(l)], boxes[i], pooled, sampling_ratio, out + i * per_box);
  }
}

}  // namespace dfgap::engine::detect
