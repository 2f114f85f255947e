#include "model/engine/detect/paste_mask.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstring>

namespace dfgap::engine::detect {

namespace {

// One axis of F.interpolate(mode="bilinear", align_corners=False) from `in` to `out` samples
// (upsample_bilinear2d's compute_indices_weights_linear): source index, its neighbour offset
// (0 at the last sample) and the neighbour's weight.
struct Axis {
  int i0 = 0, i1 = 0;
  float w0 = 1, w1 = 0;
};

Axis linear_axis(int dst, int in, int out) {
  const float scale = static_cast<float>(in) / static_cast<float>(out);
  float src = scale * (static_cast<float>(dst) + 0.5f) - 0.5f;
  if (src < 0) src = 0;
  Axis a;
  a.i0 = std::min(static_cast<int>(std::floor(src)), in - 1);
  a.i1 = a.i0 + (a.i0 < in - 1 ? 1 : 0);
  a.w1 = std::min(std::max(src - static_cast<float>(a.i0), 0.0f), 1.0f);
  a.w0 = 1.0f - a.w1;
  return a;
}

}  // namespace

Box box_to_view(const Box& box, int net_size, int height, int width) {
  const auto sx = static_cast<float>(static_cast<double>(width) / net_size);
  const auto sy = static_cast<float>(static_cast<double>(height) / net_size);
  return Box{box.x1 * sx, box.y1 * sy, box.x2 * sx, box.y2 * sy};
}

bool paste_mask(const float* mask, int m, const Box& box, int height, int width, float threshold,
                uint8_t* out) {
  std::memset(out, 0, static_cast<size_t>(height) * static_cast<size_t>(width));
  // expand_masks / expand_boxes: the mask padded by one zero pixel each side, the box grown by
  // (m + 2) / m about its centre, then truncated to integers (.to(torch.int64))
  const int padded = m + 2;
  const auto scale = static_cast<float>(static_cast<double>(padded) / m);
  const float w_half = (box.x2 - box.x1) * 0.5f * scale;
  const float h_half = (box.y2 - box.y1) * 0.5f * scale;
  const float x_c = (box.x2 + box.x1) * 0.5f, y_c = (box.y2 + box.y1) * 0.5f;
  const auto bx0 = static_cast<int64_t>(x_c - w_half), bx1 = static_cast<int64_t>(x_c + w_half);
  const auto by0 = static_cast<int64_t>(y_c - h_half), by1 = static_cast<int64_t>(y_c + h_half);
  // paste_mask_in_image: resized to (h, w) = box sides + 1 (at least 1), its visible part
  const int w = static_cast<int>(std::max<int64_t>(bx1 - bx0 + 1, 1));
  const int h = static_cast<int>(std::max<int64_t>(by1 - by0 + 1, 1));
  const int64_t x0 = std::max<int64_t>(bx0, 0), x1 = std::min<int64_t>(bx1 + 1, width);
  const int64_t y0 = std::max<int64_t>(by0, 0), y1 = std::min<int64_t>(by1 + 1, height);
  const auto at = [&](int r, int c) {
    return (r < 1 || r > m || c < 1 || c > m) ? 0.0f
                                              : mask[static_cast<size_t>(r - 1) * static_cast<size_t>(m) +
                                                     static_cast<size_t>(c - 1)];
  };
  uint8_t any = 0;
  // the columns in tiles whose x taps are worked out once, not again on every row
  constexpr int64_t kTile = 256;
  std::array<Axis, kTile> ax;
  for (int64_t xt = x0; xt < x1; xt += kTile) {
    const int64_t xe = std::min(xt + kTile, x1);
    for (int64_t x = xt; x < xe; ++x) ax[static_cast<size_t>(x - xt)] = linear_axis(static_cast<int>(x - bx0), padded, w);
    for (int64_t y = y0; y < y1; ++y) {
      const Axis ay = linear_axis(static_cast<int>(y - by0), padded, h);
      uint8_t* row = out + static_cast<size_t>(y) * static_cast<size_t>(width);
      for (int64_t x = xt; x < xe; ++x) {
        const Axis& a = ax[static_cast<size_t>(x - xt)];
        // upsample's Interpolate: the row taps blended along x, then the two rows along y
        const float top = at(ay.i0, a.i0) * a.w0 + at(ay.i0, a.i1) * a.w1;
        const float bottom = at(ay.i1, a.i0) * a.w0 + at(ay.i1, a.i1) * a.w1;
        const float v = top * ay.w0 + bottom * ay.w1;
        row[x] = v > threshold ? kMaskInside : uint8_t{0};
        any |= row[x];
      }
    }
  }
  return any != 0;
}

}  // namespace dfgap::engine::detect
