#include "model/engine/ops/xnnpack/test_pools.h"

#include <cstdlib>
#include <cstdio>
#include <map>

namespace dfgap::engine::ops::xnn {

const ThreadPool& testing_pool(size_t threads) {
  static std::map<size_t, ThreadPool> pools;
  auto it = pools.find(threads);
  if (it == pools.end()) {
    Result<ThreadPool> p = ThreadPool::create(threads);
    if (!p) {
      std::fprintf(stderr, "%s\n", p.error().message.c_str());
      std::abort();
    }
    it = pools.emplace(threads, std::move(*p)).first;
  }
  return it->second;
}

}  // namespace dfgap::engine::ops::xnn
