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
  // row_scale (LayerScale's gamma, [out]) folded into the weight rows and bias at setup.
  Result<TensorId> linear(const std::string& fc, TensorId x, const Tensor* row_scale = nullptr);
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
