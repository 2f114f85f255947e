#pragma once
// The convolution's index walk, shared by the float and int8 reference kernels so both visit the
// same taps in the same order and differ only in arithmetic. Not a public header of the engine.
#include <cstdint>

#include "model/engine/ops/conv2d.h"

namespace dfgap::engine::ops {

// Calls visit(out_index, oc, taps) for each output element; taps(f) calls f(x_index, w_index) for
// every in-bounds (ky, kx, ic) tap (zero padding contributes nothing), in (ky, kx, ic) order.
template <class Visit>
void for_each_conv2d_output(const Conv2dParams& p, const Shape& in, const Shape& w, const Shape& out,
                            Visit&& visit) {
  const int64_t h = in[1], wd = in[2], cin = in[3];
  const int64_t kh = w[1], kw = w[2], cig = w[3];
  const int64_t cout = out[3], cog = cout / p.groups;
  for (int64_t n = 0; n < out[0]; ++n)
    for (int64_t oy = 0; oy < out[1]; ++oy)
      for (int64_t ox = 0; ox < out[2]; ++ox)
        for (int64_t oc = 0; oc < cout; ++oc) {
          const int64_t g = oc / cog;
          auto taps = [&](auto&& f) {
            for (int64_t ky = 0; ky < kh; ++ky) {
              const int64_t iy = oy * p.stride_h - p.pad_top + ky * p.dilation_h;
              if (iy < 0 || iy >= h) continue;
              for (int64_t kx = 0; kx < kw; ++kx) {
                const int64_t ix = ox * p.stride_w - p.pad_left + kx * p.dilation_w;
                if (ix < 0 || ix >= wd) continue;
                const int64_t x_base = ((n * h + iy) * wd + ix) * cin + g * cig;
                const int64_t w_base = ((oc * kh + ky) * kw + kx) * cig;
                for (int64_t ic = 0; ic < cig; ++ic) f(x_base + ic, w_base + ic);
              }
            }
          };
          visit(((n * out[1] + oy) * out[2] + ox) * cout + oc, oc, taps);
        }
}

}  // namespace dfgap::engine::ops
