#include "model/engine/ops/resize.h"

#include <algorithm>

#include "model/engine/ops/check.h"

namespace dfgap::engine::ops {

Status check_resize_bilinear2x(const Tensor& input, const Tensor& output) {
  if (Status s = check_tensor(input, DType::kF32, 4, "resize input"); !s) return s;
  if (Status s = check_tensor(output, DType::kF32, 4, "resize output"); !s) return s;
  const Shape& in = input.shape;
  return check_shape(output, Shape{in[0], 2 * in[1], 2 * in[2], in[3]}, "resize output");
}

namespace {
struct Tap {
  int64_t lo, hi;
  float w_lo, w_hi;
};
// torch's area_pixel_compute_source_index with scale 1/2, then its neighbour and lambda rule.
Tap source_tap(int64_t dst, int64_t size) {
  const float src = std::max(0.5f * (static_cast<float>(dst) + 0.5f) - 0.5f, 0.0f);
  const int64_t lo = static_cast<int64_t>(src);
  const float w_hi = src - static_cast<float>(lo);
  return {lo, lo + (lo < size - 1 ? 1 : 0), 1.0f - w_hi, w_hi};
}
}  // namespace

Status resize_bilinear2x_ref(const Tensor& input, const Tensor& output) {
  if (Status s = check_resize_bilinear2x(input, output); !s) return s;
  const int64_t nb = input.shape[0], h = input.shape[1], w = input.shape[2], c = input.shape[3];
  const float* x = input.as<const float>();
  float* y = output.as<float>();
  for (int64_t b = 0; b < nb; ++b)
    for (int64_t oy = 0; oy < 2 * h; ++oy) {
      const Tap ty = source_tap(oy, h);
      for (int64_t ox = 0; ox < 2 * w; ++ox) {
        const Tap tx = source_tap(ox, w);
        const float* r0 = x + (b * h + ty.lo) * w * c;
        const float* r1 = x + (b * h + ty.hi) * w * c;
        float* out = y + ((b * 2 * h + oy) * 2 * w + ox) * c;
        for (int64_t ch = 0; ch < c; ++ch)
          out[ch] = ty.w_lo * (tx.w_lo * r0[tx.lo * c + ch] + tx.w_hi * r0[tx.hi * c + ch]) +
                    ty.w_hi * (tx.w_lo * r1[tx.lo * c + ch] + tx.w_hi * r1[tx.hi * c + ch]);
      }
    }
  return Status::Ok();
}

}  // namespace dfgap::engine::ops
