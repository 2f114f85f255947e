#include "model/engine/ops/xnnpack/thread_pool.h"

#include <gtest/gtest.h>

namespace dfgap::engine::ops::xnn {
namespace {

TEST(XnnThreadPool, HasTheConfiguredThreadCountAndRefusesZero) {
  for (size_t n : {1u, 2u, 3u}) {
    Result<ThreadPool> p = ThreadPool::create(n);
    ASSERT_TRUE(p.ok()) << p.error().message;
    EXPECT_EQ(p->threads(), n);
  }
  Result<ThreadPool> zero = ThreadPool::create(0);
  ASSERT_FALSE(zero.ok());
  EXPECT_NE(zero.error().message.find(">= 1"), std::string::npos);
}

}  // namespace
}  // namespace dfgap::engine::ops::xnn
