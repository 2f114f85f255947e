// After setup, running the assembled graph allocates nothing: every malloc-family call on any
// thread during repeated runs is counted (model/engine/allocation_counter.cc, linked in).
#include <chrono>
#include <cstdio>

#include <gtest/gtest.h>

#include "model/engine/allocation_counter.h"
#include "model/engine/graph/test_network.h"

namespace dfgap::engine::graph {
namespace {

using dfgap::engine::testing::count_allocations;

class GraphNoAllocation : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!dfgap::engine::testing::kCountingAllocations) GTEST_SKIP() << "allocation hooks are off under AddressSanitizer";
  }
};

// The zero below proves something only if the hook sees the builder's own allocations.
TEST_F(GraphNoAllocation, HookSeesSetup) {
  EXPECT_GT(count_allocations([] { ASSERT_TRUE(testing::build_segmentation().ok()); }), 0);
}

TEST_F(GraphNoAllocation, RepeatedRunsAllocateNothing) {
  Result<testing::SegmentationNetwork> net = testing::build_segmentation();
  ASSERT_TRUE(net.ok()) << net.error().message;
  const Tensor& image = net->graph.tensor(net->features.image);
  auto fill = [&] {
    float* x = image.as<float>();
    for (int64_t i = 0; i < image.shape.elements(); ++i) x[i] = static_cast<float>(i % 251) / 250.0f;
  };
  fill();
  ASSERT_TRUE(net->graph.run().ok());  // warm-up
  bool ok = true;
  constexpr int kRuns = 3;
  const auto start = std::chrono::steady_clock::now();
  const long calls = count_allocations([&] {
    for (int i = 0; i < kRuns; ++i) {
      fill();
      ok = net->graph.run().ok() && ok;
    }
  });
  const std::chrono::duration<double, std::milli> took = std::chrono::steady_clock::now() - start;
  EXPECT_TRUE(ok);
  EXPECT_EQ(calls, 0);
  std::printf("%d runs, %.0f ms per run (%zu steps)\n", kRuns, took.count() / kRuns, net->graph.steps());
}

}  // namespace
}  // namespace dfgap::engine::graph
