// The stage grouping on made-up step lists and on the shipped model's real graph, and the medians.
#include "model/bench/stages.h"

#include <gtest/gtest.h>

#include "model/bench/timing.h"
#include "model/engine/graph/pose_test_network.h"
#include "model/engine/graph/test_network.h"

namespace dfgap::bench {
namespace {

TEST(BenchStages, ModulePrefixes) {
  EXPECT_EQ(stage_of("seg.backbone.conv1.0"), "backbone");
  EXPECT_EQ(stage_of("seg.mpm.components"), "MPM");
  EXPECT_EQ(stage_of("seg.mpmx.a"), "seg.mpmx");  // a prefix of a module name is not the module
  EXPECT_EQ(stage_of("seg.fuse.0"), "fuse + pyramid");
  EXPECT_EQ(stage_of("seg.lateral2.0"), "fuse + pyramid");
  EXPECT_EQ(stage_of("seg.down4.0"), "fuse + pyramid");
  EXPECT_EQ(stage_of("seg.rpn.proposals"), "RPN + heads");
  EXPECT_EQ(stage_of("seg.det.box_head.fc6"), "RPN + heads");
  EXPECT_EQ(stage_of("seg.det.paste_masks"), "part masks");
  EXPECT_EQ(stage_of("pose.vit.blocks.0.attn"), "pose ViT");
  EXPECT_EQ(stage_of("pose.crop"), "pose crop");
  EXPECT_EQ(stage_of("pose.kp_head.0"), "pose heads");
  EXPECT_EQ(stage_of("other.thing.x"), "other.thing");
  EXPECT_EQ(stage_of("concat"), "");
}

TEST(BenchStages, OperationStepsJoinTheModuleBefore) {
  const std::vector<std::string> names = {"normalize",     "normalize",        "seg.backbone.conv1.0", "gelu",
                                          "avg_pool",      "seg.mpm.fc",       "concat",               "seg.fuse.0",
                                          "seg.rpn.head",  "seg.det.roi_align", "pose.inputs",         "pose.vit.patch",
                                          "gelu",          "pose.kp_head"};
  const std::vector<Stage> s = group_stages(names);
  ASSERT_EQ(s.size(), 6u);
  EXPECT_EQ(s[0].name, "backbone");
  EXPECT_EQ(s[0].steps, (std::vector<size_t>{0, 1, 2, 3, 4}));
  EXPECT_EQ(s[1].name, "MPM");
  EXPECT_EQ(s[1].steps, (std::vector<size_t>{5, 6}));
  EXPECT_EQ(s[2].name, "fuse + pyramid");
  EXPECT_EQ(s[3].name, "RPN + heads");
  EXPECT_EQ(s[3].steps, (std::vector<size_t>{8, 9}));
  // The ViT finishes before the heads, though the heads' count check runs first.
  EXPECT_EQ(s[4].name, "pose ViT");
  EXPECT_EQ(s[4].steps, (std::vector<size_t>{11, 12}));
  EXPECT_EQ(s[5].name, "pose heads");
  EXPECT_EQ(s[5].steps, (std::vector<size_t>{10, 13}));
  EXPECT_TRUE(group_stages({}).empty());
}

// The shipped model's segmentation graph: every step in exactly one stage, the stages in order.
TEST(BenchStages, ShippedSegmentationGraph) {
  Result<engine::graph::testing::SegmentationNetwork> net = engine::graph::testing::build_segmentation();
  ASSERT_TRUE(net.ok()) << net.error().message;
  const std::vector<Stage> s = group_stages(net->graph.step_names());
  ASSERT_EQ(s.size(), 5u);
  EXPECT_EQ(s[0].name, "backbone");
  EXPECT_EQ(s[1].name, "MPM");
  EXPECT_EQ(s[2].name, "fuse + pyramid");
  EXPECT_EQ(s[3].name, "RPN + heads");
  EXPECT_EQ(s[4].name, "part masks");
  std::vector<int> seen(net->graph.steps(), 0);
  for (const Stage& st : s)
    for (size_t i : st.steps) ++seen.at(i);
  for (size_t i = 0; i < seen.size(); ++i) EXPECT_EQ(seen[i], 1) << net->graph.step_names()[i];
  EXPECT_EQ(net->graph.step_names().front(), "normalize");
  EXPECT_EQ(s[0].steps.front(), 0u);
}

TEST(BenchStages, ShippedPoseGraph) {
  Result<engine::graph::testing::PoseNetwork> net = engine::graph::testing::build_pose(2);
  ASSERT_TRUE(net.ok()) << net.error().message;
  const std::vector<Stage> s = group_stages(net->graph.step_names());
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].name, "pose ViT");
  EXPECT_EQ(s[1].name, "pose heads");
  EXPECT_EQ(s[0].steps.size() + s[1].steps.size(), net->graph.steps());
}

TEST(BenchTiming, MediansPerStageAndFrame) {
  EXPECT_EQ(median({}), 0);
  EXPECT_EQ(median({3, 1, 2}), 2);
  EXPECT_EQ(median({4, 1, 3, 2}), 2.5);
  const std::vector<Stage> stages = {{"a", {0, 1}}, {"b", {2}}};
  // Three iterations; stage a sums to 3, 30, 5 ms; b to 1, 1, 100 ms; frames 4, 31, 105 ms.
  const std::vector<std::vector<int64_t>> ns = {{1'000'000, 2'000'000, 1'000'000},
                                                {10'000'000, 20'000'000, 1'000'000},
                                                {2'000'000, 3'000'000, 100'000'000}};
  const FrameTiming t = summarize(stages, ns);
  ASSERT_EQ(t.stages.size(), 2u);
  EXPECT_EQ(t.stages[0].name, "a");
  EXPECT_EQ(t.stages[0].steps, 2u);
  EXPECT_DOUBLE_EQ(t.stages[0].median_ms, 5.0);
  EXPECT_DOUBLE_EQ(t.stages[1].median_ms, 1.0);
  EXPECT_DOUBLE_EQ(t.whole_ms, 31.0);
}

}  // namespace
}  // namespace dfgap::bench
