#include "model/engine/graph/graph.h"

#include <algorithm>
#include <chrono>
#include <utility>

namespace dfgap::engine::graph {

Status Graph::run() const {
  const std::span<const Tensor> views(views_);
  for (size_t i = 0; i < steps_.size(); ++i)
    if (Status s = steps_[i](views); !s) return with_context(step_names_[i], s.error());
  return Status::Ok();
}

Status Graph::run_observed(const std::function<Status(size_t step)>& after_step) const {
  const std::span<const Tensor> views(views_);
  for (size_t i = 0; i < steps_.size(); ++i) {
    if (Status s = steps_[i](views); !s) return with_context(step_names_[i], s.error());
    if (Status s = after_step(i); !s) return with_context(step_names_[i], s.error());
  }
  return Status::Ok();
}

TensorId GraphBuilder::input(std::string name, const Shape& shape, DType dtype) {
  const TensorId id = tensor(std::move(name), shape, dtype);
  tensors_.back().request.first_op = 0;
  return id;
}

TensorId GraphBuilder::tensor(std::string name, const Shape& shape, DType dtype) {
  return tensor(std::move(name), shape, dtype, Quantization{});
}

TensorId GraphBuilder::tensor(std::string name, const Shape& shape, DType dtype, Quantization quant) {
  const int next = static_cast<int>(steps_.size());
  Entry e{shape, dtype, quant, BufferRequest{std::move(name), static_cast<size_t>(shape.elements()) * dtype_size(dtype), next, next}};
  tensors_.push_back(std::move(e));
  return static_cast<TensorId>(tensors_.size() - 1);
}

void GraphBuilder::step(std::string name, std::vector<TensorId> reads, std::vector<TensorId> writes, Step run) {
  const int op = static_cast<int>(steps_.size());
  for (TensorId id : reads) {
    BufferRequest& r = tensors_[static_cast<size_t>(id)].request;
    r.last_op = std::max(r.last_op, op);
  }
  for (TensorId id : writes) {
    BufferRequest& r = tensors_[static_cast<size_t>(id)].request;
    r.last_op = std::max(r.last_op, op);
  }
  step_names_.push_back(std::move(name));
  steps_.push_back(std::move(run));
  factories_.emplace_back();
}

void GraphBuilder::step_at_build(std::string name, std::vector<TensorId> reads, std::vector<TensorId> writes,
                                 StepFactory make) {
  step(std::move(name), std::move(reads), std::move(writes), Step{});
  factories_.back() = std::move(make);
}

void GraphBuilder::output(TensorId id) { tensors_[static_cast<size_t>(id)].output = true; }

float* GraphBuilder::weights(size_t floats) {
  weights_.push_back(std::make_unique<float[]>(floats));
  return weights_.back().get();
}

Result<Graph> GraphBuilder::build(size_t read_pad, size_t weight_bytes) {
  const int last = std::max(0, static_cast<int>(steps_.size()) - 1);
  std::vector<BufferRequest> requests;
  requests.reserve(tensors_.size());
  for (const Entry& e : tensors_) {
    BufferRequest r = e.request;
    if (e.output) r.last_op = last;  // alive to the end, for the caller
    r.first_op = std::min(r.first_op, last);
    r.last_op = std::max(std::min(r.last_op, last), r.first_op);
    r.bytes += read_pad;
    requests.push_back(std::move(r));
  }
  Result<ArenaPlan> plan = plan_arena(requests);
  if (!plan) return with_context("graph arena", plan.error());
  Result<Arena> arena = Arena::create(*plan);
  if (!arena) return with_context("graph arena", arena.error());
  Graph g;
  g.views_.reserve(tensors_.size());
  for (size_t i = 0; i < tensors_.size(); ++i) {
    Result<Tensor> v = arena->view(i, tensors_[i].dtype, tensors_[i].shape);
    if (!v) return with_context("graph tensor " + tensors_[i].request.name, v.error());
    v->quant = tensors_[i].quant;
    g.views_.push_back(*v);
  }
  for (size_t i = 0; i < steps_.size(); ++i) {
    if (!factories_[i]) continue;
    Result<Step> made = factories_[i](g.views_);
    if (!made) return with_context(step_names_[i], made.error());
    steps_[i] = std::move(*made);
  }
  g.report_ = plan_report(requests, *plan, weight_bytes);
  g.plan_ = std::move(*plan);
  g.arena_ = std::move(*arena);
  g.step_names_ = std::move(step_names_);
  g.steps_ = std::move(steps_);
  g.weights_ = std::move(weights_);
  return g;
}

Status Graph::run_profiled(std::span<int64_t> ns_per_step) const {
  if (ns_per_step.size() != steps_.size())
    return Error{"run_profiled: " + std::to_string(ns_per_step.size()) + " entries for " +
                 std::to_string(steps_.size()) + " steps"};
  const std::span<const Tensor> views(views_);
  using Clock = std::chrono::steady_clock;
  for (size_t i = 0; i < steps_.size(); ++i) {
    const Clock::time_point start = Clock::now();
    const Status s = steps_[i](views);
    ns_per_step[i] = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start).count();
    if (!s) return with_context(step_names_[i], s.error());
  }
  return Status::Ok();
}

}  // namespace dfgap::engine::graph
