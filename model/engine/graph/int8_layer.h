#pragma once
// A convolution or linear layer the quantizer made int8 (quantize/, docs/quantization.md). In
// the model file: "<layer>.weight" i8, quantized per output channel (a conv's OIHW there, OHWI
// in the WeightBlock; a linear's [out, in]), "<layer>.bias" i32 in units of input_scale *
// weight_scale (optional), no batch norm (the quantizer folded it), and in the config
// `int8.layers.<layer>` the per-tensor quantization of the layer's input and output:
//   {"input": {"scale": s, "zero_point": z}, "output": {"scale": s, "zero_point": z}}
// It runs between float tensors as three steps: quantize the input, the int8 kernel,
// dequantize the output. So any layer can be int8 or float on its own (the quantizer's mixed
// precision), and every op without an int8 kernel keeps its float one.
#include <string>

#include <nlohmann/json.hpp>

#include "common/result.h"
#include "model/engine/graph/layers.h"

namespace dfgap::engine::graph {

struct Int8LayerQuantization {
  Quantization input, output;
};

// config.int8.layers.<layer>, checked: scales finite and > 0, zero points in [-128, 127].
Result<Int8LayerQuantization> int8_layer_quantization(const nlohmann::json& config, const std::string& layer);

// What Layers::conv and Layers::linear(_after_bn) do for an i8 weight. Every check (shapes,
// scales, the kernels' requantization range) is made here, at setup.
Result<TensorId> add_int8_conv(Layers& l, const std::string& conv, const std::string& bn, TensorId x,
                               ops::Conv2dParams p);
Result<TensorId> add_int8_linear(Layers& l, const std::string& fc, const std::string& bn, TensorId x);

}  // namespace dfgap::engine::graph
