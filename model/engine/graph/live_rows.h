#pragma once
// Dense layers over the live rows of a batch the arena holds for the worst case: the RoI heads'
// batches are sized by configuration (post-NMS proposals, detections per image) while the rows
// that hold a box this frame are counted by an int32 [1] tensor (the RPN's or the detections'
// count). Shapes are checked once at build; the step then cannot fail. The RoI heads' linears
// follow Layers::xnnpack like the convolutions: fc6 (3136 inputs per RoI) is the box head's
// largest layer.
#include <string>

#include "common/result.h"
#include "model/engine/graph/layers.h"

namespace dfgap::engine::graph {

// The heads' dense layers as the file has them: f32 weight and bias, or the quantizer's int8
// weight (per output channel) and i32 bias (graph/int8_layer.h), with module the state_dict
// name where int8.layers.<module> holds the activation quantization. A float layer is recorded
// in Layers::quantizable under that name (columns_from_file: see QuantizableLayer).
struct DenseWeights {
  std::string module;
  Tensor weight, bias;
  std::vector<int32_t> columns_from_file;
};

// The module's ".weight" and ".bias" in either form. Error: missing, or a shape other than rank.
Result<DenseWeights> dense_weights(const Layers& l, const std::string& module, int rank);

// nn.Linear (weight [out, in], bias [out]) over x [rows, ...], each row flattened to its `in`
// values -> [rows, out]: over the first count rows only, on the reference kernel or with
// l.xnnpack on XNNPACK (set up again for the count when it changes, without allocating). An int8 layer quantizes its
// input, runs the int8 kernel and dequantizes, over the same rows.
Result<TensorId> live_rows_linear(Layers& l, const std::string& name, const DenseWeights& w, TensorId x, TensorId count,
                                  bool relu);

// nn.Conv2d (weight OHWI, bias [out]) over x [rows, H, W, C], the first count rows only, as
// live_rows_linear.
Result<TensorId> live_rows_conv(Layers& l, const std::string& name, const DenseWeights& w, TensorId x, TensorId count,
                                ops::Conv2dParams p);

// The live count read from an int32 [1] tensor, clamped to [0, rows].
int64_t live_rows(const Tensor& count, int64_t rows);

}  // namespace dfgap::engine::graph
