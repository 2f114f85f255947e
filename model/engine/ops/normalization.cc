#include "model/engine/ops/normalization.h"

#include <cmath>

#include <Eigen/Core>

#include "model/engine/ops/check.h"

namespace dfgap::engine::ops {

static Status check_channel_vector(const Tensor* t, int64_t c, const char* what) {
  if (t == nullptr) return Error{std::string(what) + ": missing"};
  if (Status s = check_tensor(*t, DType::kF32, 1, what); !s) return s;
  return check_shape(*t, Shape{c}, what);
}

static Status check_same(const Tensor& input, const Tensor& output, const char* what) {
  if (Status s = check_tensor(input, DType::kF32, -1, what); !s) return s;
  if (Status s = check_tensor(output, DType::kF32, -1, what); !s) return s;
  if (input.shape.rank < 1) return Error{std::string(what) + ": rank 0"};
  return check_shape(output, input.shape, what);
}

Status layernorm_ref(const Tensor& input, const Tensor& gamma, const Tensor& beta, float eps,
                     const Tensor& output) {
  if (Status s = check_same(input, output, "layernorm"); !s) return s;
  const int64_t c = input.shape[input.shape.rank - 1], rows = input.shape.elements() / c;
  if (Status s = check_channel_vector(&gamma, c, "layernorm gamma"); !s) return s;
  if (Status s = check_channel_vector(&beta, c, "layernorm beta"); !s) return s;
  const float* x = input.as<const float>();
  const float* g = gamma.as<const float>();
  const float* b = beta.as<const float>();
  float* y = output.as<float>();
  for (int64_t r = 0; r < rows; ++r) {
    const float* xr = x + r * c;
    float mean = 0.0f;
    for (int64_t i = 0; i < c; ++i) mean += xr[i];
    mean /= static_cast<float>(c);
    float var = 0.0f;
    for (int64_t i = 0; i < c; ++i) var += (xr[i] - mean) * (xr[i] - mean);
    var /= static_cast<float>(c);
    const float inv = 1.0f / std::sqrt(var + eps);
    for (int64_t i = 0; i < c; ++i) y[r * c + i] = (xr[i] - mean) * inv * g[i] + b[i];
  }
  return Status::Ok();
}

Status layernorm(const Tensor& input, const Tensor& gamma, const Tensor& beta, float eps, const Tensor& output) {
  if (Status s = check_same(input, output, "layernorm"); !s) return s;
  const int64_t c = input.shape[input.shape.rank - 1], rows = input.shape.elements() / c;
  if (Status s = check_channel_vector(&gamma, c, "layernorm gamma"); !s) return s;
  if (Status s = check_channel_vector(&beta, c, "layernorm beta"); !s) return s;
  using Row = Eigen::Map<const Eigen::ArrayXf>;
  const Row g(gamma.as<const float>(), c), b(beta.as<const float>(), c);
  for (int64_t r = 0; r < rows; ++r) {
    const Row x(input.as<const float>() + r * c, c);
    Eigen::Map<Eigen::ArrayXf> y(output.as<float>() + r * c, c);
    const float mean = x.mean();
    const float var = (x - mean).square().mean();
    const float inv = 1.0f / std::sqrt(var + eps);
    y = (x - mean) * inv * g + b;
  }
  return Status::Ok();
}

static Status check_bn(const BatchNormParams& bn, int64_t c) {
  if (Status s = check_channel_vector(bn.mean, c, "batchnorm mean"); !s) return s;
  if (Status s = check_channel_vector(bn.var, c, "batchnorm var"); !s) return s;
  if (Status s = check_channel_vector(bn.gamma, c, "batchnorm gamma"); !s) return s;
  return check_channel_vector(bn.beta, c, "batchnorm beta");
}

Status batchnorm_ref(const BatchNormParams& bn, const Tensor& input, const Tensor& output) {
  if (Status s = check_same(input, output, "batchnorm"); !s) return s;
  const int64_t c = input.shape[input.shape.rank - 1], rows = input.shape.elements() / c;
  if (Status s = check_bn(bn, c); !s) return s;
  const float *mean = bn.mean->as<const float>(), *var = bn.var->as<const float>();
  const float *g = bn.gamma->as<const float>(), *b = bn.beta->as<const float>();
  const float* x = input.as<const float>();
  float* y = output.as<float>();
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t i = 0; i < c; ++i)
      y[r * c + i] = (x[r * c + i] - mean[i]) / std::sqrt(var[i] + bn.eps) * g[i] + b[i];
  return Status::Ok();
}

}  // namespace dfgap::engine::ops
