#pragma once
// Inference-time batch norm after a convolution is an affine map per output channel, so it
// folds into the convolution's weights and bias and costs nothing in the loop:
//   s[o] = gamma[o] / sqrt(var[o] + eps),  w'[o] = w[o] * s[o],
//   b'[o] = (b[o] - mean[o]) * s[o] + beta[o]   (b = 0 for a convolution without bias).
// The graph builder decides which convolution a batch norm follows; this does the arithmetic.
#include <span>

#include "common/result.h"

namespace dfgap::engine {

// w_ohwi holds out_channels blocks of (kh * kw * in) weights, OHWI; bias is empty or one per
// output channel; gamma, beta, mean, var one per output channel. Writes w_out (the size of
// w_ohwi) and b_out (one per output channel); they may alias w_ohwi and bias.
Status fold_batch_norm(std::span<const float> w_ohwi, std::span<const float> bias, std::span<const float> gamma,
                       std::span<const float> beta, std::span<const float> mean, std::span<const float> var,
                       float eps, std::span<float> w_out, std::span<float> b_out);

}  // namespace dfgap::engine
