// After setup, running the assembled graph allocates nothing: every malloc-family call on any
// thread during repeated runs is counted (common/malloc_counter.h, which replaces malloc in this binary).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "common/malloc_counter.h"
#include "model/engine/graph/golden.h"
#include "model/engine/graph/test_network.h"

namespace dfgap::engine::graph {
namespace {

using dfgap::malloc_counter::allocations_in;

class GraphNoAllocation : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!dfgap::malloc_counter::kAvailable) GTEST_SKIP() << "allocation hooks are off under the sanitizers";
  }
};

// The zero below proves something only if the hook sees the builder's own allocations.
TEST_F(GraphNoAllocation, HookSeesSetup) {
  EXPECT_GT(allocations_in([] { ASSERT_TRUE(testing::build_segmentation().ok()); }), 0);
}

// Reference kernels only, then the convolutions on XNNPACK with 1 and 2 threads. The golden
// input with the golden file's score threshold, so the RoI heads have detections to work on:
// every step of the heads runs (a frame without detections would skip the mask head's work).
void expect_no_allocation(const ops::xnn::ThreadPool* pool, const char* what) {
  Result<ModelFile> golden = ModelFile::open(testing::golden_path());
  ASSERT_TRUE(golden.ok()) << golden.error().message << " (ctest's GraphGolden writes it)";
  Result<testing::HeadOptions> heads = testing::golden_head_options(*golden);
  ASSERT_TRUE(heads.ok()) << heads.error().message;
  Result<testing::SegmentationNetwork> net = testing::build_segmentation(pool, *heads);
  ASSERT_TRUE(net.ok()) << net.error().message;
  const Tensor& image = net->graph.tensor(net->features.image);
  ASSERT_TRUE(testing::load_nhwc(*golden, "seg.view0.input", image).ok());
  const std::vector<float> frame(image.as<const float>(), image.as<const float>() + image.shape.elements());
  auto fill = [&](const std::vector<float>& f) { std::copy(f.begin(), f.end(), image.as<float>()); };
  auto detections_on = [&](const std::vector<float>& f) {
    fill(f);
    EXPECT_TRUE(net->graph.run().ok());
    return *net->graph.tensor(net->detections.count).as<const int32_t>();
  };
  const int32_t detections = detections_on(frame);  // warm-up
  const int32_t parts = *net->graph.tensor(net->parts.count).as<const int32_t>();
  ASSERT_GT(detections, 0) << what;
  ASSERT_GT(parts, 0) << what;
  // A second frame with another non-zero detection count, so that the layers over live rows set
  // their XNNPACK operators up again inside the counted runs: the golden view with more and
  // more of its right side grey.
  std::vector<float> other;
  int32_t other_detections = 0;
  const int64_t h = image.shape[1], w = image.shape[2], c = image.shape[3];
  for (int64_t grey_from = w / 2; grey_from > 0 && (other_detections == 0 || other_detections == detections);
       grey_from -= w / 8) {
    other = frame;
    for (int64_t y = 0; y < h; ++y)
      for (int64_t x = grey_from; x < w; ++x)
        for (int64_t ch = 0; ch < c; ++ch) other[static_cast<size_t>((y * w + x) * c + ch)] = 0.5f;
    other_detections = detections_on(other);
  }
  ASSERT_GT(other_detections, 0) << what;
  ASSERT_NE(other_detections, detections) << what;
  bool ok = true;
  constexpr int kRuns = 4;
  const auto start = std::chrono::steady_clock::now();
  std::vector<int64_t> ns_per_step(net->graph.steps());
  const long calls = allocations_in([&] {
    for (int i = 0; i < kRuns; ++i) {
      fill(i % 2 == 0 ? frame : other);
      ok = net->graph.run().ok() && ok;
    }
    fill(other);
    ok = net->graph.run_profiled(ns_per_step).ok() && ok;  // what the benchmark calls
  });
  const std::chrono::duration<double, std::milli> took = std::chrono::steady_clock::now() - start;
  EXPECT_TRUE(ok) << what;
  EXPECT_EQ(calls, 0) << what;
  std::printf("%s: %d runs, %.0f ms per run (%zu steps, %d and %d detections, %d part masks)\n", what, kRuns + 1,
              took.count() / (kRuns + 1), net->graph.steps(), detections, other_detections, parts);
}

TEST_F(GraphNoAllocation, RepeatedRunsAllocateNothing) { expect_no_allocation(nullptr, "reference"); }

TEST_F(GraphNoAllocation, RepeatedRunsWithXnnpackAllocateNothing) {
  for (size_t threads : {1u, 2u}) {
    Result<ops::xnn::ThreadPool> pool = ops::xnn::ThreadPool::create(threads);
    ASSERT_TRUE(pool.ok()) << pool.error().message;
    expect_no_allocation(&*pool, threads == 1 ? "xnnpack conv, 1 thread" : "xnnpack conv, 2 threads");
  }
}

}  // namespace
}  // namespace dfgap::engine::graph
