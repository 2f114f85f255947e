#pragma once
// Normalizations over the channel (last) dimension of NHWC / token tensors.
#include "common/result.h"
#include "model/engine/tensor.h"

namespace dfgap::engine::ops {

// torch.nn.LayerNorm(C, eps) on x [..., C]: biased variance, gamma and beta [C].
Status layernorm_ref(const Tensor& input, const Tensor& gamma, const Tensor& beta, float eps,
                     const Tensor& output);
// The same with Eigen's vectorized row reductions (the reference's scalar sums cannot be
// vectorized without reassociating them); checked against layernorm_ref.
Status layernorm(const Tensor& input, const Tensor& gamma, const Tensor& beta, float eps, const Tensor& output);

// Inference BatchNorm over the last dim: (x - mean) / sqrt(var + eps) * gamma + beta. The graph
// folds BN into the preceding conv; this is the oracle of that folding, and the kernel for a BN
// that cannot be folded (Rolling-UNet's Lo2 applies BN after a ReLU).
struct BatchNormParams {
  const Tensor* mean;
  const Tensor* var;
  const Tensor* gamma;
  const Tensor* beta;
  float eps = 1e-5f;
};
Status batchnorm_ref(const BatchNormParams& bn, const Tensor& input, const Tensor& output);
// (Folding a BN into the conv before it is done at load: model/engine/batch_norm_fold.h.)

}  // namespace dfgap::engine::ops
