#include "model/engine/ops/pool.h"

#include <algorithm>
#include <limits>

#include "model/engine/ops/check.h"

namespace dfgap::engine::ops {

Status check_pool2d(const Pool2dParams& p, const Tensor& input, const Tensor& output) {
  if (Status s = check_tensor(input, DType::kF32, 4, "pool input"); !s) return s;
  if (Status s = check_tensor(output, DType::kF32, 4, "pool output"); !s) return s;
  const Shape& in = input.shape;
  if (p.kernel < 1 || p.stride < 1 || in[1] < p.kernel || in[2] < p.kernel)
    return Error{"pool: kernel " + std::to_string(p.kernel) + " stride " + std::to_string(p.stride) +
                 " does not fit input " + shape_string(in)};
  return check_shape(output, Shape{in[0], (in[1] - p.kernel) / p.stride + 1, (in[2] - p.kernel) / p.stride + 1, in[3]},
                     "pool output");
}

template <class Reduce>
static void pool(const Pool2dParams& p, const Tensor& input, const Tensor& output, float init,
                 Reduce reduce, float post_scale) {
  const int64_t h = input.shape[1], w = input.shape[2], c = input.shape[3];
  const float* x = input.as<const float>();
  float* y = output.as<float>();
  for (int64_t b = 0; b < output.shape[0]; ++b)
    for (int64_t oy = 0; oy < output.shape[1]; ++oy)
      for (int64_t ox = 0; ox < output.shape[2]; ++ox)
        for (int64_t ch = 0; ch < c; ++ch) {
          float acc = init;
          for (int64_t ky = 0; ky < p.kernel; ++ky)
            for (int64_t kx = 0; kx < p.kernel; ++kx)
              acc = reduce(acc, x[((b * h + oy * p.stride + ky) * w + ox * p.stride + kx) * c + ch]);
          y[((b * output.shape[1] + oy) * output.shape[2] + ox) * c + ch] = acc * post_scale;
        }
}

Status max_pool2d_ref(const Pool2dParams& p, const Tensor& input, const Tensor& output) {
  if (Status s = check_pool2d(p, input, output); !s) return s;
  pool(p, input, output, -std::numeric_limits<float>::infinity(),
       [](float a, float v) { return std::max(a, v); }, 1.0f);
  return Status::Ok();
}

Status avg_pool2d_ref(const Pool2dParams& p, const Tensor& input, const Tensor& output) {
  if (Status s = check_pool2d(p, input, output); !s) return s;
  pool(p, input, output, 0.0f, [](float a, float v) { return a + v; },
       1.0f / static_cast<float>(p.kernel * p.kernel));
  return Status::Ok();
}

}  // namespace dfgap::engine::ops
