#pragma once
// The pose stage runs on a batch of part crops planned for a configured maximum (the arena holds
// the worst case) of which a count tensor says how many are live this frame; its steps work on
// those only (and so do the RoI heads' layers over their live rows: live_rows.h). Here: reading the count, views of the live rows, and XNNPACK operators whose batch
// follows the count (set up again, without allocating, when it changes).
#include <cstdint>
#include <functional>

#include <xnnpack.h>

#include "common/result.h"
#include "model/engine/ops/conv2d.h"
#include "model/engine/ops/xnnpack/operator.h"
#include "model/engine/tensor.h"

namespace dfgap::engine::graph {

// The live part count: count [1] int32 clamped to [0, max_parts] (the pose stage's first step
// refuses a count outside it, so the clamp only guards the steps after it).
int live_parts(const Tensor& count, int64_t max_parts);

// The first n entries of t along its first dimension.
Tensor leading(const Tensor& t, int64_t n);

// An XNNPACK operator created and set up at build for the full batch, then set up again for the
// live part count whenever that changed since the previous frame. XNNPACK's setup of a fully
// connected or convolution operator only recomputes its work split (an IGEMM convolution keeps
// its indirection buffer while the image size is unchanged), so this allocates nothing per
// frame: the pose no-allocation test runs changing counts to show it.
class LiveOperator {
 public:
  using Setup = std::function<xnn_status(xnn_operator_t, size_t parts)>;
  LiveOperator(const ops::xnn::ThreadPool& pool, ops::xnn::Operator::Handle op, Setup setup, int parts)
      : pool_(&pool), op_(std::move(op)), setup_(std::move(setup)), parts_(parts) {}

  // Runs the operator over the first `parts` parts; nothing for 0.
  Status run(int parts);

 private:
  const ops::xnn::ThreadPool* pool_;
  ops::xnn::Operator::Handle op_;
  Setup setup_;
  int parts_;  // the batch of the last setup
};

// f32 fully connected over the last dimension (ops::linear_ref's layout), input and output
// [parts, ..., in / out] with parts first.
Result<LiveOperator> live_linear_f32(const ops::xnn::ThreadPool& pool, const Tensor& input, const Tensor& weights,
                                     const Tensor* bias, const Tensor& output, bool relu = false);
// f32 NHWC convolution (ops::conv2d_ref's geometry), the batch being the parts.
Result<LiveOperator> live_conv2d_f32(const ops::xnn::ThreadPool& pool, const ops::Conv2dParams& p,
                                     const Tensor& input, const Tensor& weights, const Tensor* bias,
                                     const Tensor& output);

// The int8 layer's three steps over the live parts (graph/int8_layer.h): f32 -> qs8 with the
// output's quantization, qs8 -> f32 with the input's, over the last dimension as ops/convert.h.
Result<LiveOperator> live_quantize_f32(const ops::xnn::ThreadPool& pool, const Tensor& input, const Tensor& output);
Result<LiveOperator> live_dequantize_f32(const ops::xnn::ThreadPool& pool, const Tensor& input, const Tensor& output);
// qc8 fully connected over the last dimension (ops::linear_q8_ref's layout). XNNPACK here has
// no qc8 fully connected operator: a 1x1 qc8 convolution over rows x 1 x 1 pixels is one (a
// GEMM, no indirection buffer), as ops/xnnpack/linear.cc's linear_qc8.
Result<LiveOperator> live_linear_qc8(const ops::xnn::ThreadPool& pool, const Tensor& input, const Tensor& weights,
                                     const Tensor* bias, const Tensor& output, bool relu = false);
// qc8 NHWC convolution (ops::conv2d_q8_ref's geometry), the batch being the parts.
Result<LiveOperator> live_conv2d_qc8(const ops::xnn::ThreadPool& pool, const ops::Conv2dParams& p,
                                     const Tensor& input, const Tensor& weights, const Tensor* bias,
                                     const Tensor& output);

}  // namespace dfgap::engine::graph
