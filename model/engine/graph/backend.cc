#include "model/engine/graph/backend.h"

#include <memory>
#include <utility>

#include "model/engine/graph/layers.h"

namespace dfgap::engine::graph {

Step operator_step(ops::xnn::Operator op) {
  auto shared = std::make_shared<ops::xnn::Operator>(std::move(op));
  return [shared](std::span<const Tensor>) { return shared->run(); };
}

void add_backend_step(Layers& l, const std::string& name, std::vector<TensorId> reads, std::vector<TensorId> writes,
                      OperatorMaker on_xnnpack, Step reference) {
  if (l.xnnpack == nullptr) {
    l.graph.step(name, std::move(reads), std::move(writes), std::move(reference));
    return;
  }
  const ops::xnn::ThreadPool* pool = l.xnnpack;
  l.graph.step_at_build(name, std::move(reads), std::move(writes),
                        [pool, make = std::move(on_xnnpack)](std::span<const Tensor> v) -> Result<Step> {
                          Result<ops::xnn::Operator> op = make(*pool, v);
                          if (!op) return op.error();
                          return operator_step(std::move(*op));
                        });
}

}  // namespace dfgap::engine::graph
