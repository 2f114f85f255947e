#include "model/engine/ops/activation.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Core>
#include <unsupported/Eigen/SpecialFunctions>

#include "model/engine/ops/check.h"

namespace dfgap::engine::ops {

template <class F>
static Status map(const Tensor& input, const Tensor& output, const char* what, F f) {
  if (Status s = check_tensor(input, DType::kF32, -1, what); !s) return s;
  if (Status s = check_tensor(output, DType::kF32, -1, what); !s) return s;
  if (Status s = check_shape(output, input.shape, what); !s) return s;
  const float* x = input.as<const float>();
  float* y = output.as<float>();
  for (int64_t i = 0, n = input.shape.elements(); i < n; ++i) y[i] = f(x[i]);
  return Status::Ok();
}

Status gelu_ref(const Tensor& input, const Tensor& output) {
  return map(input, output, "gelu", [](float x) {
    return x * 0.5f * (1.0f + std::erf(x * static_cast<float>(M_SQRT1_2)));
  });
}

Status gelu(const Tensor& input, const Tensor& output) {
  if (Status s = check_tensor(input, DType::kF32, -1, "gelu"); !s) return s;
  if (Status s = check_tensor(output, DType::kF32, -1, "gelu"); !s) return s;
  if (Status s = check_shape(output, input.shape, "gelu"); !s) return s;
  const auto n = static_cast<Eigen::Index>(input.shape.elements());
  const Eigen::Map<const Eigen::ArrayXf> x(input.as<const float>(), n);
  Eigen::Map<Eigen::ArrayXf> y(output.as<float>(), n);
  y = x * 0.5f * (1.0f + (x * static_cast<float>(M_SQRT1_2)).erf());
  return Status::Ok();
}

Status sigmoid_ref(const Tensor& input, const Tensor& output) {
  return map(input, output, "sigmoid", [](float x) { return 1.0f / (1.0f + std::exp(-x)); });
}

Status exp_ref(const Tensor& input, const Tensor& output) {
  return map(input, output, "exp", [](float x) { return std::exp(x); });
}

Status relu_ref(const Tensor& input, const Tensor& output) {
  return map(input, output, "relu", [](float x) { return std::max(x, 0.0f); });
}

void softmax_row(const float* x, int64_t n, float* y) {
  float top = x[0];
  for (int64_t i = 1; i < n; ++i) top = std::max(top, x[i]);
  float sum = 0.0f;
  for (int64_t i = 0; i < n; ++i) sum += (y[i] = std::exp(x[i] - top));
  const float inv = 1.0f / sum;
  for (int64_t i = 0; i < n; ++i) y[i] *= inv;
}

Status softmax_ref(const Tensor& input, const Tensor& output) {
  if (Status s = check_tensor(input, DType::kF32, -1, "softmax input"); !s) return s;
  if (Status s = check_tensor(output, DType::kF32, -1, "softmax output"); !s) return s;
  if (Status s = check_shape(output, input.shape, "softmax output"); !s) return s;
  if (input.shape.rank < 1) return Error{"softmax input: rank 0"};
  const int64_t n = input.shape[input.shape.rank - 1], rows = input.shape.elements() / n;
  for (int64_t r = 0; r < rows; ++r)
    softmax_row(input.as<const float>() + r * n, n, output.as<float>() + r * n);
  return Status::Ok();
}

}  // namespace dfgap::engine::ops
