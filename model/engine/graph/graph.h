#pragma once
// A network as the engine runs it: a list of steps over tensors that all live in one arena. The
// builder collects each intermediate's shape and the steps that write and read it; build() plans
// the arena from those lifetimes (plan_arena), allocates it once and resolves every tensor to its
// view. run() then only calls the steps, in order: no allocation, no throw, per frame.
//
// Steps receive the resolved views by tensor id rather than holding pointers, so a Graph can be
// moved after it is built; weights a step needs (folded at setup) are owned by the graph.
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/result.h"
#include "model/engine/arena.h"
#include "model/engine/arena_planner.h"
#include "model/engine/tensor.h"

namespace dfgap::engine::graph {

using TensorId = int;
// One step of the frame loop: reads and writes the views it was given ids of at build time.
using Step = std::function<Status(std::span<const Tensor> views)>;
// Makes a step once the views' arena addresses are known (at build): what an XNNPACK operator,
// created and set up with fixed addresses, needs.
using StepFactory = std::function<Result<Step>(std::span<const Tensor> views)>;
// The view a step was given the id of.
inline const Tensor& at(std::span<const Tensor> views, TensorId id) { return views[static_cast<size_t>(id)]; }

class Graph {
 public:
  // Every step in order; the first failing step's error, prefixed by its name.
  Status run() const;
  // run(), calling after_step(i) once step i has run, while the tensors it read and wrote still
  // hold their values (later steps reuse arena buffers): how calibration sees every layer's
  // input and output. Offline tools only; it stops at the first error of a step or the callback.
  Status run_observed(const std::function<Status(size_t step)>& after_step) const;
  const Tensor& tensor(TensorId id) const { return views_[static_cast<size_t>(id)]; }
  const ArenaPlan& plan() const { return plan_; }
  const std::string& report() const { return report_; }
  size_t steps() const { return steps_.size(); }
  // The steps' names in run order (a module's state_dict name, e.g. "seg.backbone.conv1.0", or the
  // operation's, e.g. "concat", for steps that belong to no module).
  std::span<const std::string> step_names() const { return step_names_; }
  // run(), also writing each step's wall time (steady clock, nanoseconds) to ns_per_step[i] for
  // the benchmark's per-stage figures, without allocating; ns_per_step must hold steps() entries.
  // Steps after a failing one are not run and keep what the span held.
  Status run_profiled(std::span<int64_t> ns_per_step) const;

 private:
  friend class GraphBuilder;
  Arena arena_;
  ArenaPlan plan_;
  std::string report_;
  std::vector<Tensor> views_;
  std::vector<std::string> step_names_;
  std::vector<Step> steps_;
  std::vector<std::unique_ptr<float[]>> weights_;
};

class GraphBuilder {
 public:
  // A tensor the caller writes before any step runs (the frame's input; float unless said otherwise).
  TensorId input(std::string name, const Shape& shape, DType dtype = DType::kF32);
  // A tensor written by the next step added (float unless said otherwise).
  TensorId tensor(std::string name, const Shape& shape, DType dtype = DType::kF32);
  // An int8 activation with its per-tensor quantization (set on the view at build).
  TensorId tensor(std::string name, const Shape& shape, DType dtype, Quantization quant);
  // Appends a step reading `reads` and writing `writes` (each written tensor must have been made
  // by tensor() since the previous step, or be written in place by a step that also reads it).
  void step(std::string name, std::vector<TensorId> reads, std::vector<TensorId> writes, Step run);
  // The same, with the step made at build() from the resolved views.
  void step_at_build(std::string name, std::vector<TensorId> reads, std::vector<TensorId> writes,
                     StepFactory make);
  // Keeps the tensor alive to the end of the graph: what the caller reads after run().
  void output(TensorId id);
  // By value: every tensor() call may move the entries, so a reference would dangle.
  Shape shape(TensorId id) const { return tensors_[static_cast<size_t>(id)].shape; }
  std::string name(TensorId id) const { return tensors_[static_cast<size_t>(id)].request.name; }
  // The index the next step added will have.
  size_t step_count() const { return steps_.size(); }
  // Storage for weights made at setup (folded batch norms), owned by the graph once built.
  float* weights(size_t floats);

  // Plans and allocates the arena; every tensor's planned bytes include `read_pad` bytes after
  // it (XNNPACK reads up to xnn::kReadPadBytes past the end of its inputs). weight_bytes: for the
  // plan report only.
  Result<Graph> build(size_t read_pad, size_t weight_bytes);

 private:
  struct Entry {
    Shape shape;
    DType dtype = DType::kF32;
    Quantization quant;
    BufferRequest request;
    bool output = false;
  };
  std::vector<Entry> tensors_;
  std::vector<std::string> step_names_;
  std::vector<Step> steps_;
  std::vector<StepFactory> factories_;  // parallel to steps_; empty where the step is made already
  std::vector<std::unique_ptr<float[]>> weights_;
};

}  // namespace dfgap::engine::graph
