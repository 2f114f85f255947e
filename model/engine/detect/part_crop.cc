#include "model/engine/detect/part_crop.h"

#include <algorithm>
#include <cstddef>

#include "model/engine/detect/affine_crop.h"

namespace dfgap::engine::detect {

namespace {
constexpr float kMean[3] = {0.485f, 0.456f, 0.406f};
constexpr float kStd[3] = {0.229f, 0.224f, 0.225f};
}  // namespace

bool mask_box(const uint8_t* mask, int h, int w, double crop_context, CropBox* box, double min_side) {
  int x0 = w, x1 = -1, y0 = h, y1 = -1;
  for (int y = 0; y < h; ++y) {
    const uint8_t* row = mask + static_cast<size_t>(y) * static_cast<size_t>(w);
    for (int x = 0; x < w; ++x) {
      if (!row[x]) continue;
      x0 = std::min(x0, x);
      x1 = std::max(x1, x);
      y0 = std::min(y0, y);
      y1 = std::max(y1, y);
    }
  }
  if (x1 < 0) return false;
  const double side = std::max(crop_context * std::max(x1 - x0 + 1, y1 - y0 + 1), min_side);
  *box = CropBox{(x0 + x1) / 2.0, (y0 + y1) / 2.0, side};
  return true;
}

// warp_matrix and _warp: crop pixel (a, b) samples the image at (s a + ou, s b + ov), crop.py's
// cv::warpAffine call (WARP_INVERSE_MAP, bilinear, constant 0 border) as affine_crop computes it
// bit for bit without allocating (OpenCV's own call allocates inside itself on every call).
void crop_part(const uint8_t* rgb, const uint8_t* mask, int h, int w, const CropBox& box, int size,
               double outside_gain, uint8_t* scratch, float* out) {
  const double s = box.side / size;
  const double ou = box.u - box.side / 2.0 + s / 2.0;
  const double ov = box.v - box.side / 2.0 + s / 2.0;
  uint8_t* warped = scratch;
  uint8_t* soft = scratch + 3 * static_cast<size_t>(size) * static_cast<size_t>(size);
  affine_crop(rgb, h, w, 3, s, ou, ov, size, warped);
  affine_crop(mask, h, w, 1, s, ou, ov, size, soft);
  // value = rgb / 255 * (g + (1 - g) m / 255) in float32, then (value - mean) / std
  const auto base = static_cast<float>(outside_gain);
  const auto keep = static_cast<float>(1.0 - outside_gain);
  const size_t n = static_cast<size_t>(size) * static_cast<size_t>(size);
  for (size_t i = 0; i < n; ++i) {
    const float gain = base + keep * (static_cast<float>(soft[i]) / 255.0f);
    for (size_t ch = 0; ch < 3; ++ch) {
      const float value = static_cast<float>(warped[3 * i + ch]) / 255.0f * gain;
      out[3 * i + ch] = (value - kMean[ch]) / kStd[ch];
    }
  }
}

}  // namespace dfgap::engine::detect
