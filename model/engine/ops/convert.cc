#include "model/engine/ops/convert.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "model/engine/ops/check.h"

namespace dfgap::engine::ops {

Status check_convert(const Tensor& input, const Tensor& output, DType from, DType to) {
  if (Status s = check_tensor(input, from, -1, "convert input"); !s) return s;
  if (Status s = check_tensor(output, to, -1, "convert output"); !s) return s;
  if (Status s = check_shape(output, input.shape, "convert output"); !s) return s;
  if (input.shape.rank < 1) return Error{"convert input: rank 0"};
  const Quantization& q = from == DType::kI8 ? input.quant : output.quant;
  if (!(q.scale > 0.0f) || !std::isfinite(q.scale) || q.zero_point < -128 || q.zero_point > 127)
    return Error{"convert: quantization scale " + std::to_string(q.scale) + " zero point " +
                 std::to_string(q.zero_point) + " is not a valid int8 quantization"};
  return Status::Ok();
}

Status quantize_ref(const Tensor& input, const Tensor& output) {
  if (Status s = check_convert(input, output, DType::kF32, DType::kI8); !s) return s;
  const float inv = 1.0f / output.quant.scale;
  const auto zp = static_cast<float>(output.quant.zero_point);
  const float* x = input.as<const float>();
  int8_t* y = output.as<int8_t>();
  for (int64_t i = 0, n = input.shape.elements(); i < n; ++i) {
    const float v = std::min(std::max(x[i] * inv, -128.0f - zp), 127.0f - zp);
    y[i] = static_cast<int8_t>(std::nearbyint(v) + zp);
  }
  return Status::Ok();
}

Status dequantize_ref(const Tensor& input, const Tensor& output) {
  if (Status s = check_convert(input, output, DType::kI8, DType::kF32); !s) return s;
  const int8_t* x = input.as<const int8_t>();
  float* y = output.as<float>();
  for (int64_t i = 0, n = input.shape.elements(); i < n; ++i)
    y[i] = input.quant.scale * static_cast<float>(int32_t{x[i]} - input.quant.zero_point);
  return Status::Ok();
}

}  // namespace dfgap::engine::ops
