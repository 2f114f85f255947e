#include "model/engine/ops/linear.h"

#include <algorithm>
#include <string>

#include "model/engine/ops/check.h"

namespace dfgap::engine::ops {

Status check_linear(const Tensor& input, const Tensor& weights, const Tensor* bias,
                    const Tensor& output, DType activation, DType weight, DType bias_type) {
  if (Status s = check_tensor(input, activation, -1, "linear input"); !s) return s;
  if (Status s = check_tensor(weights, weight, 2, "linear weights"); !s) return s;
  if (Status s = check_tensor(output, activation, input.shape.rank, "linear output"); !s) return s;
  if (input.shape.rank < 1) return Error{"linear input: rank 0"};
  const int last = input.shape.rank - 1;
  if (input.shape[last] != weights.shape[1])
    return Error{"linear: input " + shape_string(input.shape) + " does not match weights [out, in] " +
                 shape_string(weights.shape)};
  Shape want = input.shape;
  want[last] = weights.shape[0];
  if (Status s = check_shape(output, want, "linear output"); !s) return s;
  if (bias) {
    if (Status s = check_tensor(*bias, bias_type, 1, "linear bias"); !s) return s;
    return check_shape(*bias, Shape{weights.shape[0]}, "linear bias");
  }
  return Status::Ok();
}

Status linear_ref(const Tensor& input, const Tensor& weights, const Tensor* bias,
                  const Tensor& output, bool relu) {
  if (Status s = check_linear(input, weights, bias, output, DType::kF32, DType::kF32, DType::kF32); !s)
    return s;
  const int64_t in = weights.shape[1], out = weights.shape[0], rows = input.shape.elements() / in;
  const float* x = input.as<const float>();
  const float* w = weights.as<const float>();
  const float* b = bias ? bias->as<const float>() : nullptr;
  float* y = output.as<float>();
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t o = 0; o < out; ++o) {
      float acc = b ? b[o] : 0.0f;
      for (int64_t i = 0; i < in; ++i) acc += x[r * in + i] * w[o * in + i];
      y[r * out + o] = relu ? std::max(acc, 0.0f) : acc;
    }
  return Status::Ok();
}

}  // namespace dfgap::engine::ops
