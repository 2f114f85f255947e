// After setup, running the pose stage allocates nothing, also when the live part count changes
// between frames (the XNNPACK operators are set up again then): every malloc-family call on any
// thread during repeated runs is counted (common/malloc_counter.h, which replaces malloc in this
// binary). The crop step is counted the same way (its warp is detect/affine_crop, not
// cv::warpAffine, which makes 36 heap calls inside itself per call).
#include <chrono>
#include <cstdio>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "common/malloc_counter.h"
#include "model/engine/graph/golden.h"
#include "model/engine/graph/part_crops.h"
#include "model/engine/graph/pose_test_network.h"
#include "model/engine/ops/xnnpack/operator.h"

namespace dfgap::engine::graph {
namespace {

using dfgap::malloc_counter::allocations_in;

constexpr int kMaxParts = 16;

class GraphPoseNoAllocation : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!dfgap::malloc_counter::kAvailable) GTEST_SKIP() << "allocation hooks are off under the sanitizers";
  }
};

TEST_F(GraphPoseNoAllocation, HookSeesSetup) {
  EXPECT_GT(allocations_in([] { ASSERT_TRUE(testing::build_pose(2).ok()); }), 0);
}

// Runs with the live count going parts, 1, parts, 0, parts after one warm-up run.
void expect_no_allocation(const ops::xnn::ThreadPool* pool, const char* what) {
  Result<ModelFile> golden = ModelFile::open(testing::golden_path());
  ASSERT_TRUE(golden.ok()) << golden.error().message;
  Result<testing::PoseNetwork> net = testing::build_pose(kMaxParts, pool);
  ASSERT_TRUE(net.ok()) << net.error().message;
  Result<int> parts = testing::load_pose_inputs(*golden, *net);
  ASSERT_TRUE(parts.ok()) << parts.error().message;
  int32_t& count = *net->graph.tensor(net->inputs.count).as<int32_t>();
  // The inputs are written before every run, as a frame loop does (the arena reuses their memory).
  const Tensor inputs[] = {net->graph.tensor(net->inputs.crops), net->graph.tensor(net->inputs.geometry),
                           net->graph.tensor(net->inputs.classes)};
  std::vector<std::vector<uint8_t>> frame;
  for (const Tensor& t : inputs) frame.emplace_back(t.as<uint8_t>(), t.as<uint8_t>() + t.bytes());
  auto write_inputs = [&] {
    for (size_t i = 0; i < frame.size(); ++i) std::memcpy(inputs[i].data, frame[i].data(), frame[i].size());
  };
  ASSERT_TRUE(net->graph.run().ok());  // warm-up
  const int counts[] = {*parts, 1, *parts, 0, *parts};
  bool ok = true;
  const auto start = std::chrono::steady_clock::now();
  const long calls = allocations_in([&] {
    for (int n : counts) {
      write_inputs();
      count = n;
      ok = net->graph.run().ok() && ok;
    }
  });
  const std::chrono::duration<double, std::milli> took = std::chrono::steady_clock::now() - start;
  EXPECT_TRUE(ok) << what;
  EXPECT_EQ(calls, 0) << what;
  std::printf("%s: counts %d 1 %d 0 %d, %.0f ms per run (%zu steps)\n", what, *parts, *parts, *parts,
              took.count() / 5, net->graph.steps());
}

TEST_F(GraphPoseNoAllocation, RepeatedRunsAllocateNothing) { expect_no_allocation(nullptr, "pose, reference"); }

TEST_F(GraphPoseNoAllocation, RepeatedRunsWithXnnpackAllocateNothing) {
  for (size_t threads : {1u, 2u}) {
    Result<ops::xnn::ThreadPool> pool = ops::xnn::ThreadPool::create(threads);
    ASSERT_TRUE(pool.ok()) << pool.error().message;
    expect_no_allocation(&*pool, threads == 1 ? "pose, xnnpack linears, 1 thread" : "pose, xnnpack linears, 2 threads");
  }
}

TEST_F(GraphPoseNoAllocation, CropStepAllocatesNothing) {
  const int h = 240, w = 320;
  GraphBuilder b;
  const PartCropInputs in{b.input("image", Shape{h, w, 3}, DType::kU8), b.input("masks", Shape{kMaxParts, h, w}, DType::kU8),
                          b.input("classes", Shape{kMaxParts}, DType::kI32), b.input("count", Shape{1}, DType::kI32)};
  const nlohmann::json pose = {{"crop_size", 112}, {"crop_context", 1.3}, {"outside_mask_gain", 0.3}};
  Result<PartCrops> crops = add_part_crops(b, pose, {w, h, 300.0, 300.0, 160.0, 120.0}, in);
  ASSERT_TRUE(crops.ok()) << crops.error().message;
  b.output(crops->crops);
  Result<Graph> g = b.build(ops::xnn::kReadPadBytes, 0);
  ASSERT_TRUE(g.ok()) << g.error().message;
  uint8_t* rgb = g->tensor(in.image).as<uint8_t>();
  for (int i = 0; i < h * w * 3; ++i) rgb[i] = static_cast<uint8_t>(i * 7);
  uint8_t* masks = g->tensor(in.masks).as<uint8_t>();
  std::memset(masks, 0, size_t(kMaxParts) * h * w);
  for (int m = 0; m < 3; ++m)  // a small, a large and a border-crossing part
    for (int y = 10 + 60 * m; y < 40 + 80 * m && y < h; ++y)
      for (int x = 5 + 100 * m; x < 30 + 110 * m && x < w; ++x) masks[(m * h + y) * w + x] = 255;
  std::memset(g->tensor(in.classes).data, 0, sizeof(int32_t) * kMaxParts);
  *g->tensor(in.count).as<int32_t>() = 3;
  ASSERT_TRUE(g->run().ok());  // warm-up
  bool ok = true;
  constexpr int kRuns = 3, kParts = 3;
  const long calls = allocations_in([&] {
    for (int i = 0; i < kRuns; ++i) ok = g->run().ok() && ok;
  });
  EXPECT_TRUE(ok);
  EXPECT_EQ(*g->tensor(crops->count).as<const int32_t>(), kParts);
  EXPECT_EQ(calls, 0) << "in " << kRuns << " runs of " << kParts << " parts";
}

}  // namespace
}  // namespace dfgap::engine::graph
