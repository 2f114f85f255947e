#pragma once
// The engine's one pthreadpool, created at init with a configured thread count and shared by every
// XNNPACK operator; creating it also initializes XNNPACK (once per process, idempotent).
#include <cstddef>
#include <memory>

#include <pthreadpool.h>

#include "common/result.h"

namespace dfgap::engine::ops::xnn {

// XNNPACK's process-wide initialization; every operator factory calls it before creating.
Status initialize_xnnpack();

class ThreadPool {
 public:
  // threads >= 1; 1 runs every operator on the calling thread.
  static Result<ThreadPool> create(size_t threads);

  pthreadpool_t get() const { return pool_.get(); }
  size_t threads() const { return pthreadpool_get_threads_count(pool_.get()); }

 private:
  struct Destroy {
    void operator()(pthreadpool_t p) const { pthreadpool_destroy(p); }
  };
  explicit ThreadPool(pthreadpool_t p) : pool_(p) {}
  std::unique_ptr<pthreadpool, Destroy> pool_;
};

}  // namespace dfgap::engine::ops::xnn
