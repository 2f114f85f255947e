#include "model/engine/ops/xnnpack/thread_pool.h"

#include <string>

#include <xnnpack.h>

namespace dfgap::engine::ops::xnn {

Status initialize_xnnpack() {
  const xnn_status s = xnn_initialize(nullptr);
  if (s != xnn_status_success)
    return Error{"xnn_initialize failed (status " + std::to_string(static_cast<int>(s)) +
                 "; unsupported_hardware is 5)"};
  return Status::Ok();
}

Result<ThreadPool> ThreadPool::create(size_t threads) {
  if (threads < 1) return Error{"thread pool: thread count must be >= 1, got 0"};
  if (Status s = initialize_xnnpack(); !s) return s.error();
  pthreadpool_t p = pthreadpool_create(threads);
  if (p == nullptr) return Error{"pthreadpool_create(" + std::to_string(threads) + ") failed"};
  return ThreadPool(p);
}

}  // namespace dfgap::engine::ops::xnn
