#pragma once
// MaskRCNNPredictor's conv5_mask + ReLU (detect/mask_head.h's deconv2x2_relu) as an XNNPACK
// deconvolution: created and set up once with the arena addresses, for the whole batch.
#include "common/result.h"
#include "model/engine/ops/xnnpack/operator.h"
#include "model/engine/tensor.h"

namespace dfgap::engine::detect::xnn {

// ConvTranspose2d(cin, cout, kernel 2, stride 2, padding 0) then ReLU: input [n, h, w, cin],
// weights OHWI [cout, 2, 2, cin] (deconv_weight_from_torch's), bias [cout], output
// [n, 2h, 2w, cout]. Views are checked here; the operator then only runs.
Result<ops::xnn::Operator> deconv2x2_relu(const ops::xnn::ThreadPool& pool, const Tensor& input, const Tensor& weights,
                                          const Tensor& bias, const Tensor& output);

}  // namespace dfgap::engine::detect::xnn
