#include "model/engine/ops/channel_roll.h"

#include "model/engine/ops/check.h"

namespace dfgap::engine::ops {

Status channel_roll_ref(const Tensor& input, RollAxis axis, int sign, const Tensor& output) {
  if (Status s = check_tensor(input, DType::kF32, 4, "channel_roll input"); !s) return s;
  if (Status s = check_tensor(output, DType::kF32, 4, "channel_roll output"); !s) return s;
  if (Status s = check_shape(output, input.shape, "channel_roll output"); !s) return s;
  if (input.data == output.data) return Error{"channel_roll: input and output must not alias"};
  const int64_t nb = input.shape[0], h = input.shape[1], w = input.shape[2], c = input.shape[3];
  const int64_t n = axis == RollAxis::kH ? h : w;
  const float* x = input.as<const float>();
  float* y = output.as<float>();
  for (int64_t b = 0; b < nb; ++b)
    for (int64_t i = 0; i < h; ++i)
      for (int64_t j = 0; j < w; ++j)
        for (int64_t ch = 0; ch < c; ++ch) {
          const int64_t pos = axis == RollAxis::kH ? i : j;
          int64_t src = (pos - sign * ch) % n;
          if (src < 0) src += n;
          const int64_t si = axis == RollAxis::kH ? src : i, sj = axis == RollAxis::kH ? j : src;
          y[((b * h + i) * w + j) * c + ch] = x[((b * h + si) * w + sj) * c + ch];
        }
  return Status::Ok();
}

}  // namespace dfgap::engine::ops
