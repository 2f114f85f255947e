#include "model/engine/detect/part_crop.h"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "model/engine/detect/affine_crop.h"

namespace dfgap::engine::detect {

namespace {
constexpr float kMean[3] = {0.485f, 0.456f, 0.406f};
constexpr float kStd[3] = {0.229f, 0.224f, 0.225f};

// A part covers a few rows of the view: the others are skipped 8 bytes at a time.
bool row_empty(const uint8_t* row, int w) {
  uint64_t any = 0;
  int x = 0;
  for (; x + 8 <= w; x += 8) {
    uint64_t word;
    std::memcpy(&word, row + x, sizeof word);
    any |= word;
  }
  for (; x < w; ++x) any |= row[x];
  return any == 0;
}
}  // namespace

bool mask_box(const uint8_t* mask, int h, int w, double crop_context, CropBox* box, double min_side) {
  const auto row_at = [&](int y) { return mask + static_cast<size_t>(y) * static_cast<size_t>(w); };
  int y0 = 0, y1 = h - 1;
  while (y0 < h && row_empty(row_at(y0), w)) ++y0;
  if (y0 == h) return false;
  while (row_empty(row_at(y1), w)) --y1;
  int x0 = w, x1 = -1;
  for (int y = y0; y <= y1; ++y) {
    const uint8_t* row = row_at(y);
    int a = 0, b = w - 1;
    while (a < x0 && !row[a]) ++a;
    while (b > x1 && !row[b]) --b;
    x0 = std::min(x0, a);
    x1 = std::max(x1, b);
  }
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
