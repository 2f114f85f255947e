#pragma once
// The PyTorch modules the DFGAP graph is made of, each added to a GraphBuilder as steps (on
// XNNPACK or the reference kernels: backend.h), with its weights found in the WeightBlock by the
// module's state_dict name ("<module>.weight", ".bias", a batch norm's ".running_mean" ...).
// Everything that can be
// decided from the weights is decided here, at setup: batch norms are folded, shapes checked.
// The WeightBlock must outlive the graph (steps read its views in place).
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "common/result.h"
#include "model/engine/graph/graph.h"
#include "model/engine/ops/channel_roll.h"
#include "model/engine/ops/conv2d.h"
#include "model/engine/ops/xnnpack/thread_pool.h"
#include "model/engine/weight_block.h"

namespace dfgap::engine::graph {

inline constexpr float kBatchNormEps = 1e-5f;  // nn.BatchNorm2d's default, which the model keeps

// A float convolution or linear layer as the graph runs it (batch norm folded), for the
// quantizer: which step computes it, what it reads and writes, and the weights it would quantize.
struct QuantizableLayer {
  std::string module;      // the nn.Conv2d / nn.Linear state_dict name, e.g. "seg.backbone.conv1.0"
  std::string batch_norm;  // the folded nn.BatchNorm2d's name, or empty
  bool linear = false;
  TensorId input = -1, output = -1;
  size_t step = 0;
  ops::Conv2dParams params;  // convolutions
  Tensor weights;  // f32, folded: OHWI (conv) or [out, in] (linear)
  Tensor bias;     // f32 [out]; data null when the layer has neither bias nor batch norm
  // A batch sized for the worst case: only the first rows counted here ([1] int32) are live.
  TensorId live_rows = -1;
  // Where the graph reordered a linear's input columns at setup (fc6 reads NHWC RoIs): graph
  // column j is the file's column columns_from_file[j]. Empty: the file's order.
  std::vector<int32_t> columns_from_file;
};

struct Layers {
  GraphBuilder& graph;
  const WeightBlock& weights;
  // When set, the layers XNNPACK has run as its operators on this pool (backend.h: made at build
  // with the arena addresses, weights packed then); otherwise on the reference kernels.
  const ops::xnn::ThreadPool* xnnpack = nullptr;
  // When set, every float convolution and linear layer added is recorded here (the quantizer's
  // calibration).
  std::vector<QuantizableLayer>* quantizable = nullptr;

  // nn.Conv2d `conv` (bias if the file has one), then the nn.BatchNorm2d `bn` folded into it
  // (none when empty); p.relu fuses the ReLU after both. A conv the quantizer made int8 (an i8
  // weight in the file: int8_layer.h) runs as int8 between float tensors; its batch norm was
  // folded by the quantizer. Likewise for linear and linear_after_bn.
  Result<TensorId> conv(const std::string& conv, const std::string& bn, TensorId x, ops::Conv2dParams p);
  // nn.Linear over the channels.
  Result<TensorId> linear(const std::string& fc, TensorId x);
  // nn.Linear whose input channels from `first` on come out of the inference nn.BatchNorm2d `bn`
  // (y = r * s + t): folded into those weight columns (times s) and the bias (+ W t), so the
  // step reads r. Lo2's BN follows a ReLU and cannot fold into the conv before it; it folds here.
  Result<TensorId> linear_after_bn(const std::string& fc, const std::string& bn, int first, TensorId x);
  Result<TensorId> layernorm(const std::string& norm, float eps, TensorId x);
  Result<TensorId> max_pool2(TensorId x);
  Result<TensorId> avg_pool(int k, TensorId x);
  Result<TensorId> upsample2(TensorId x);
  Result<TensorId> roll(TensorId x, ops::RollAxis axis, int sign);
  Result<TensorId> concat(TensorId a, TensorId b);
  // In place: a += b (b of a's shape or a channel vector); gelu(a).
  void add_into(TensorId a, TensorId b);
  void gelu(TensorId a);
  // (x - mean[c]) / std[c] as x * (1 / std) + (-mean / std), two steps in place.
  void normalize(TensorId x, const float* mean, const float* std, int channels);

  Result<Tensor> weight(const std::string& name) const;
};

// The names of the rank-4 "*.weight" tensors under any of `prefixes` in the file, for
// WeightBlock::load to store as OHWI: the caller names modules whose rank-4 weights are all
// nn.Conv2d's (the mask predictor's ConvTranspose2d "seg.roi_heads.mask_predictor.conv5_mask"
// is IOHW and must stay out).
std::vector<std::string> conv_weight_names(const ModelFile& file, std::span<const std::string_view> prefixes);

}  // namespace dfgap::engine::graph
