#include "model/engine/graph/backend.h"

#include <algorithm>
#include <atomic>
#include <memory>
#include <mutex>
#include <utility>

#include <pthreadpool.h>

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

namespace {

// What each range of a parallel step reads; lives on the calling thread's stack for one run.
struct RowRanges {
  RowRanges(const RowRangeKernel* k, std::span<const Tensor> v, int64_t r, int64_t per)
      : kernel(k), views(v), rows(r), per_range(per) {}
  const RowRangeKernel* kernel;
  std::span<const Tensor> views;
  int64_t rows, per_range;
  std::atomic<bool> failed{false};
  std::mutex first_error_lock;
  Status first_error = Status::Ok();
};

void run_range(void* context, size_t i) {
  auto* r = static_cast<RowRanges*>(context);
  const int64_t begin = static_cast<int64_t>(i) * r->per_range, end = std::min(r->rows, begin + r->per_range);
  if (begin >= end || r->failed.load(std::memory_order_relaxed)) return;
  if (Status s = (*r->kernel)(r->views, begin, end); !s) {
    std::lock_guard<std::mutex> hold(r->first_error_lock);
    if (!r->failed.exchange(true)) r->first_error = s;
  }
}

}  // namespace

void add_row_parallel_step(Layers& l, const std::string& name, std::vector<TensorId> reads,
                           std::vector<TensorId> writes, int64_t rows, RowRangeKernel kernel) {
  if (l.xnnpack == nullptr || l.xnnpack->threads() < 2 || rows < 2) {
    l.graph.step(name, std::move(reads), std::move(writes),
                 [rows, kernel = std::move(kernel)](std::span<const Tensor> v) { return kernel(v, 0, rows); });
    return;
  }
  pthreadpool_t pool = l.xnnpack->get();
  // A few ranges per thread, so a thread the scheduler delays does not hold up the step.
  const auto ranges = static_cast<int64_t>(4 * l.xnnpack->threads());
  const int64_t per_range = (rows + ranges - 1) / ranges;
  l.graph.step(name, std::move(reads), std::move(writes),
               [pool, rows, per_range, kernel = std::move(kernel)](std::span<const Tensor> v) {
                 RowRanges r(&kernel, v, rows, per_range);
                 const auto count = static_cast<size_t>((rows + per_range - 1) / per_range);
                 pthreadpool_parallelize_1d(pool, run_range, &r, count, PTHREADPOOL_FLAG_DISABLE_DENORMALS);
                 return r.first_error;
               });
}

}  // namespace dfgap::engine::graph
