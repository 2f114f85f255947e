#pragma once
// Where a step runs, decided in one place per operator kind: an XNNPACK operator made at build
// from the arena addresses when the Layers have a pool, else the reference kernel.
#include <cstdint>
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

// A kernel over the rows [begin, end) of its step's work (what a row is, the step says).
using RowRangeKernel = std::function<Status(std::span<const Tensor> views, int64_t begin, int64_t end)>;

// One of our own kernels split by rows across l.xnnpack's threads (the pool XNNPACK's operators
// use, so a step between two of them does not leave the second core idle), or the whole range on
// the calling thread without a pool. The first failing range's error is the step's.
void add_row_parallel_step(Layers& l, const std::string& name, std::vector<TensorId> reads,
                           std::vector<TensorId> writes, int64_t rows, RowRangeKernel kernel);

}  // namespace dfgap::engine::graph
