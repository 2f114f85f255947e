#pragma once
// The multi-head self-attention products of model/train/dfgap/vit.py's Attention, between its
// qkv and proj Linears (which are ordinary linear kernels). qkv is that Linear's output
// [B, N, 3 * D] read as reshape(B, N, 3, heads, D / heads): q of head h is columns
// [h * hd, (h + 1) * hd), k is offset by D, v by 2 D. Per head, softmax((q * scale) k^T) v with
// scale = 1 / sqrt(hd), written to out [B, N, D] at column h * hd + d (transpose(1, 2).reshape).
//
// XNNPACK 2022's GEMMs pack a constant right-hand side at creation, and here both operands change
// every frame: the optimized kernel uses Eigen's (its blocking buffers on the stack at these
// sizes, so nothing is allocated per call).
#include "common/result.h"
#include "model/engine/tensor.h"

namespace dfgap::engine::ops {

// scratch: at least N + D / heads floats of caller memory (one row of scores, one scaled query).
Status attention_ref(const Tensor& qkv, int heads, const Tensor& scratch, const Tensor& output);
// The same per head as two matrix products and a vectorized softmax; scratch: at least N * N
// floats (one head's scores). Checked against attention_ref.
Status attention(const Tensor& qkv, int heads, const Tensor& scratch, const Tensor& output);

}  // namespace dfgap::engine::ops
