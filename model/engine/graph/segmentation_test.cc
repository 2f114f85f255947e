// The float graph against PyTorch: SegmentationNet.features of the shipped model on the golden
// input (tests/fixtures/tiny/test-seen, view 0) written by dfgap.golden, compared stage by stage.
#include "model/engine/graph/segmentation.h"

#include <cstdio>

#include <gtest/gtest.h>

#include "model/engine/graph/golden.h"
#include "model/engine/graph/test_network.h"

namespace dfgap::engine::graph {
namespace {

constexpr double kMaxRelative = 1e-3;  // max |a - b| / max |b| per tensor (the task's bound)

TEST(GraphSegmentation, BackboneMatchesTorch) {
  Result<ModelFile> golden = ModelFile::open(testing::golden_path());
  ASSERT_TRUE(golden.ok()) << golden.error().message << " (ctest's GraphGolden writes it)";
  Result<testing::SegmentationNetwork> net = testing::build_segmentation();
  ASSERT_TRUE(net.ok()) << net.error().message;
  const Graph& g = net->graph;
  std::printf("%zu steps; %s\n", g.steps(), g.report().substr(0, g.report().find('\n')).c_str());
  ASSERT_TRUE(testing::load_nhwc(*golden, "seg.view0.input", g.tensor(net->features.image)).ok());
  Status run = g.run();
  ASSERT_TRUE(run.ok()) << run.error().message;
  const std::pair<const char*, TensorId> checks[] = {{"seg.view0.backbone.global_pool4", net->features.global_pool4},
                                                     {"seg.view0.backbone.stride4", net->features.stride4},
                                                     {"seg.view0.backbone.stride8", net->features.stride8}};
  for (const auto& [name, id] : checks) {
    Result<testing::Parity> p = testing::compare_nhwc(*golden, name, g.tensor(id));
    ASSERT_TRUE(p.ok()) << p.error().message;
    std::printf("%s: max|a-b| %.3g, max|b| %.3g, relative %.3g\n", name, p->max_abs_diff, p->max_abs_want,
                p->relative());
    EXPECT_LE(p->relative(), kMaxRelative) << name;
  }
}

// The arena holds every intermediate at once only if the plan found no reuse; the plan must do
// better than the sum of all buffers and no worse than its own lower bound.
TEST(GraphSegmentation, ArenaReusesMemory) {
  Result<testing::SegmentationNetwork> net = testing::build_segmentation();
  ASSERT_TRUE(net.ok()) << net.error().message;
  const ArenaPlan& p = net->graph.plan();
  size_t sum = 0;
  for (size_t b : p.bytes) sum += b;
  EXPECT_GE(p.arena_bytes, p.peak_bytes);
  EXPECT_LT(p.arena_bytes, sum / 2);
  std::printf("arena %zu bytes, peak %zu, sum of buffers %zu\n", p.arena_bytes, p.peak_bytes, sum);
}

}  // namespace
}  // namespace dfgap::engine::graph
