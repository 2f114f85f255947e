#include "model/engine/ops/channel_roll.h"

#include <string>

#include "model/engine/ops/check.h"

namespace dfgap::engine::ops {

static Status check_roll(const Tensor& input, const Tensor& output) {
  if (Status s = check_tensor(input, DType::kF32, 4, "channel_roll input"); !s) return s;
  if (Status s = check_tensor(output, DType::kF32, 4, "channel_roll output"); !s) return s;
  if (Status s = check_shape(output, input.shape, "channel_roll output"); !s) return s;
  if (input.data == output.data) return Error{"channel_roll: input and output must not alias"};
  return Status::Ok();
}

Status channel_roll(const Tensor& input, RollAxis axis, int sign, const Tensor& output) {
  if (Status s = check_roll(input, output); !s) return s;
  return channel_roll_rows(input, axis, sign, output, 0, input.shape[0] * input.shape[1]);
}

Status channel_roll_rows(const Tensor& input, RollAxis axis, int sign, const Tensor& output, int64_t begin,
                         int64_t end) {
  if (Status s = check_roll(input, output); !s) return s;
  const int64_t nb = input.shape[0], h = input.shape[1], w = input.shape[2], c = input.shape[3];
  if (begin < 0 || end > nb * h || begin > end)
    return Error{"channel_roll: rows [" + std::to_string(begin) + ", " + std::to_string(end) + ") outside the " +
                 std::to_string(nb * h) + " rows"};
  const int64_t n = axis == RollAxis::kH ? h : w;
  if (input.shape.elements() == 0) return Status::Ok();
  // Moving one position along the rolled axis moves this many floats.
  const int64_t step = axis == RollAxis::kH ? w * c : c;
  // One step in the channels changes the shift by `sign`, kept in [0, n).
  const int64_t shift_step = sign >= 0 ? sign % n : n - (-sign) % n;
  const float* x = input.as<const float>();
  float* y = output.as<float>();
  for (int64_t row = begin; row < end; ++row) {
    const int64_t b = row / h, i = row % h;
    for (int64_t j = 0; j < w; ++j) {
      const int64_t pos = axis == RollAxis::kH ? i : j;
      const int64_t pixel = ((b * h + i) * w + j) * c;
      // The pixel with the rolled coordinate set to 0 (as an offset: never a pointer before x).
      const int64_t origin = pixel - pos * step;
      float* out = y + pixel;
      int64_t shift = 0;
      for (int64_t ch = 0; ch < c; ++ch) {
        const int64_t src = pos >= shift ? pos - shift : pos - shift + n;
        out[ch] = x[origin + src * step + ch];
        shift += shift_step;
        if (shift >= n) shift -= n;
      }
    }
  }
  return Status::Ok();
}

Status channel_roll_ref(const Tensor& input, RollAxis axis, int sign, const Tensor& output) {
  if (Status s = check_roll(input, output); !s) return s;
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
