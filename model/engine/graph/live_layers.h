#pragma once
// Layers over the live parts of a batch planned for max_parts (live_parts.h): each step reads the
// count tensor and works on the first n parts (none: the step does nothing). Every step is made
// at build (step_at_build) after its full-batch views were checked, so a step cannot fail on a
// frame for its views. Linears run on XNNPACK when the Layers name a pool.
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "common/result.h"
#include "model/engine/graph/layers.h"
#include "model/engine/graph/live_parts.h"

namespace dfgap::engine::graph {

struct LiveLayers {
  Layers& layers;
  TensorId count;  // [1] int32
  int max_parts;

  // A step over `parts` live parts (run only when there are some); `check` runs once at build on
  // the resolved views, given max_parts.
  using Run = std::function<Status(std::span<const Tensor> views, int parts)>;
  void step(std::string name, std::vector<TensorId> reads, std::vector<TensorId> writes, Run check, Run run);

  // nn.Linear `fc` over the last dim of x [max_parts, ..., in] (bias when the file has one);
  // row_scale (LayerScale's gamma, [out]) folded into the weight rows and bias at setup. A float
  // layer is recorded in Layers::quantizable with those folded weights, so the quantizer's i8
  // weight already holds the gamma: an int8 layer (an i8 weight in the file, int8_layer.h)
  // ignores row_scale and runs quantize, the int8 kernel, dequantize over the live parts.
  Result<TensorId> linear(const std::string& fc, TensorId x, const Tensor* row_scale = nullptr);

  // A layer's kernel over the live parts, given its views resolved at build (x, y): the XNNPACK
  // operator re-set-up per part count, the reference kernel on the leading parts' views, and
  // the check of the full views at build.
  struct Kernel {
    std::function<Result<LiveOperator>(const Tensor& x, const Tensor& y)> xnnpack;
    std::function<Status(const Tensor& x, const Tensor& y)> reference, check;
  };
  // x -> y [y_shape] as one step with the kernel (XNNPACK when the Layers name a pool).
  void kernel_step(const std::string& name, TensorId x, TensorId y, Kernel k);
  // The int8 layer `module` (its quantization in config.int8.layers) over x (f32) -> a new f32
  // tensor of y_shape: x quantized, the int8 kernel (i8 views), the output dequantized.
  Result<TensorId> int8_layer(const std::string& module, TensorId x, const Shape& y_shape, const Tensor& weight,
                              Kernel k);
  Result<TensorId> layernorm(const std::string& norm, float eps, TensorId x);
  // In place: gelu(a); a += b (same shape).
  void gelu(const std::string& name, TensorId a);
  void add_into(const std::string& name, TensorId a, TensorId b);
  // [P, ..., ca] ++ [P, ..., cb] along the last dim.
  Result<TensorId> concat(const std::string& name, TensorId a, TensorId b);

  // dtype f32 and the builder's shape: the check of a step whose kernel has no separate one.
  Run check_f32(std::vector<TensorId> ids) const;

  GraphBuilder& graph() const { return layers.graph; }
  Result<Tensor> weight(const std::string& name) const { return layers.weight(name); }
};

}  // namespace dfgap::engine::graph
