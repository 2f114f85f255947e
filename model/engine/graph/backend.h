#pragma once
// Where a step runs, decided in one place per operator kind: an XNNPACK operator made at build
// from the arena addresses when the Layers have a pool, else the reference kernel.
#include <functional>
#include <string>
#include <vector>

#include "common/result.h"
#include "model/engine/graph/graph.h"
#include "model/engine/ops/xnnpack/operator.h"

namespace dfgap::engine::graph {

struct Layers;

// Makes the operator once the views' addresses are known.
using OperatorMaker = std::function<Result<ops::xnn::Operator>(const ops::xnn::ThreadPool& pool,
                                                               std::span<const Tensor> views)>;

// A built XNNPACK operator as a step; shared because a Step must be copyable and it is not.
Step operator_step(ops::xnn::Operator op);

// On XNNPACK (`on_xnnpack`; the graph prefixes its errors with `name`) when l.xnnpack is set,
// else `reference`.
void add_backend_step(Layers& l, const std::string& name, std::vector<TensorId> reads, std::vector<TensorId> writes,
                      OperatorMaker on_xnnpack, Step reference);

}  // namespace dfgap::engine::graph
