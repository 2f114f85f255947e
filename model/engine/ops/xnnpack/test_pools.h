#pragma once
// Test-only: the process's thread pools of 1 and 2 threads, created on first use (the engine
// creates its one pool at init the same way).
#include <cstddef>

#include "model/engine/ops/xnnpack/thread_pool.h"

namespace dfgap::engine::ops::xnn {

const ThreadPool& testing_pool(size_t threads);

}  // namespace dfgap::engine::ops::xnn
