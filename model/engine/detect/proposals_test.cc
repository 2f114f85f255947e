#include "model/engine/detect/proposals.h"

#include <cstddef>
#include <vector>

#include <gtest/gtest.h>

#include "model/engine/detect/anchors.h"
#include "model/engine/detect/test_fixture.h"

namespace dfgap::engine::detect {
namespace {

using testing::Fixture;

std::vector<std::byte> block_for(size_t bytes) { return std::vector<std::byte>(bytes); }

// The edge config's anchors on a square image (checked against torchvision in anchors_test).
std::vector<Box> edge_anchors(int image, std::vector<int>* counts) {
  const float sizes[4][2] = {{16, 24}, {32, 48}, {64, 96}, {128, 192}};
  const float ratios[3] = {0.5f, 1.0f, 2.0f};
  std::vector<Box> all;
  for (int level = 0; level < 4; ++level) {
    Box cell[6];
    EXPECT_EQ(cell_anchors(sizes[level], ratios, cell), 6);
    const int grid = image >> (level + 2);
    std::vector<Box> a(static_cast<size_t>(grid * grid) * 6);
    EXPECT_GT(grid_anchors(cell, grid, grid, image / grid, image / grid, a), 0);
    counts->push_back(static_cast<int>(a.size()));
    all.insert(all.end(), a.begin(), a.end());
  }
  return all;
}

struct RpnRun {
  std::vector<Box> boxes;
  std::vector<float> scores;
};

RpnRun run_rpn(const Fixture& fx, const RpnConfig& cfg, size_t capacity) {
  const std::vector<float> logits = fx.f("logits"), deltas = fx.f("deltas");
  const int image = static_cast<int>(fx.f("image_size")[0]);
  std::vector<int> counts;
  const std::vector<Box> anchors = edge_anchors(image, &counts);
  std::vector<RpnLevel> levels;
  size_t start = 0, candidates = 0;
  for (int c : counts) {
    const auto n = static_cast<size_t>(c);
    levels.push_back({{&logits[start], n}, {&deltas[4 * start], 4 * n}, {&anchors[start], n}});
    candidates += std::min(n, static_cast<size_t>(cfg.pre_nms_top_n));
    start += n;
  }
  ScratchCarver counter;
  RpnScratch::carve(counter, counts.front(), static_cast<int>(candidates));
  std::vector<std::byte> block = block_for(counter.used());
  ScratchCarver carver(block);
  const RpnScratch scratch = RpnScratch::carve(carver, counts.front(), static_cast<int>(candidates));
  EXPECT_TRUE(carver.ok());
  RpnRun r{std::vector<Box>(capacity), std::vector<float>(capacity)};
  const auto side = static_cast<float>(image);
  const int n = rpn_proposals(levels, cfg, side, side, scratch, r.boxes, r.scores);
  EXPECT_GE(n, 0);
  r.boxes.resize(static_cast<size_t>(std::max(n, 0)));
  r.scores.resize(r.boxes.size());
  return r;
}

// RegionProposalNetwork.filter_proposals on the 8160 anchors of a 128 px image with random
// logits and deltas, at pre/post-NMS top-n 200/60 (about 600 candidates: batched_nms'
// coordinate-offset path) and the edge config's 500/200 (about 1400: its per-level path).
TEST(DetectRpnProposals, MatchFilterProposals) {
  Fixture fx("rpn_filter");
  for (const auto& [pre, post] : {std::pair{200, 60}, std::pair{500, 200}}) {
    RpnConfig cfg;
    cfg.pre_nms_top_n = pre;
    cfg.post_nms_top_n = post;
    const RpnRun r = run_rpn(fx, cfg, static_cast<size_t>(post));
    const std::string tag = std::to_string(pre) + "_" + std::to_string(post);
    testing::expect_near_all(testing::flatten(r.boxes), fx.f("boxes_" + tag), 1e-4f, 1e-4f, tag);
    testing::expect_near_all(r.scores, fx.f("scores_" + tag), 1e-5f, 0.0f, tag);
  }
}

TEST(DetectRpnProposals, OutputCapacityAndThresholds) {
  Fixture fx("rpn_filter");
  RpnConfig cfg;
  cfg.pre_nms_top_n = 200;
  cfg.post_nms_top_n = 60;
  const RpnRun few = run_rpn(fx, cfg, 7);  // outputs smaller than post_nms_top_n
  const std::vector<float> want = fx.f("boxes_200_60");
  testing::expect_near_all(testing::flatten(few.boxes), {want.begin(), want.begin() + 28}, 1e-4f, 1e-4f, "prefix");
  cfg.score_threshold = 1.5f;  // no probability reaches it
  EXPECT_TRUE(run_rpn(fx, cfg, 60).boxes.empty());
}

struct Detections {
  std::vector<Box> boxes;
  std::vector<float> scores;
  std::vector<int32_t> labels;
  int count = 0;
};

Detections run_detections(const Fixture& fx, const std::string& tag, const std::vector<float>& regression) {
  const std::vector<Box> proposals = fx.boxes(tag + "_proposals");
  const DetectionConfig cfg;
  ScratchCarver counter;
  DetectionScratch::carve(counter, static_cast<int>(proposals.size()), cfg.num_classes);
  std::vector<std::byte> block = block_for(counter.used());
  ScratchCarver carver(block);
  const DetectionScratch scratch = DetectionScratch::carve(carver, static_cast<int>(proposals.size()), cfg.num_classes);
  Detections d{std::vector<Box>(48), std::vector<float>(48), std::vector<int32_t>(48), 0};
  d.count = postprocess_detections(fx.f(tag + "_logits"), regression, proposals, cfg, 256, 256, scratch,
                                   d.boxes, d.scores, d.labels);
  EXPECT_GE(d.count, 0);
  d.boxes.resize(static_cast<size_t>(std::max(d.count, 0)));
  d.scores.resize(d.boxes.size());
  d.labels.resize(d.boxes.size());
  return d;
}

// RoIHeads.postprocess_detections as seg_net.py configures it, with 40 and 200 proposals
// (both over the 48-detection cap).
TEST(DetectDetections, MatchPostprocessDetections) {
  Fixture fx("detections");
  for (const std::string tag : {"few", "many"}) {
    const Detections d = run_detections(fx, tag, fx.f(tag + "_regression"));
    testing::expect_near_all(testing::flatten(d.boxes), fx.f(tag + "_boxes"), 1e-4f, 1e-4f, tag);
    testing::expect_near_all(d.scores, fx.f(tag + "_scores"), 1e-5f, 0.0f, tag);
    EXPECT_EQ(d.labels, fx.ints(tag + "_labels")) << tag;
  }
}

TEST(DetectDetections, AllScoresBelowThresholdGiveNone) {
  Fixture fx("detections");
  EXPECT_EQ(fx.f("none_count")[0], 0.0f);
  EXPECT_EQ(run_detections(fx, "none", std::vector<float>(5 * 40, 0.0f)).count, 0);
}

TEST(DetectDetections, ShortScratchIsRefused) {
  const DetectionConfig cfg;
  ScratchCarver counter;
  DetectionScratch::carve(counter, 2, cfg.num_classes);
  std::vector<std::byte> block = block_for(counter.used());
  ScratchCarver carver(block);
  const DetectionScratch scratch = DetectionScratch::carve(carver, 2, cfg.num_classes);
  const std::vector<Box> proposals(3, Box{0, 0, 10, 10});
  std::vector<Box> boxes(48);
  std::vector<float> scores(48);
  std::vector<int32_t> labels(48);
  EXPECT_EQ(postprocess_detections(std::vector<float>(30), std::vector<float>(120), proposals, cfg, 64, 64,
                                   scratch, boxes, scores, labels),
            -1);
  EXPECT_EQ(postprocess_detections({}, {}, {}, cfg, 64, 64, scratch, boxes, scores, labels), 0);
}

TEST(DetectScratch, CountingCarverSizesTheBlock) {
  ScratchCarver counter;
  EXPECT_TRUE(counter.take<float>(3).empty());
  counter.take<double>(1);
  EXPECT_EQ(counter.used(), 24u);  // 12 bytes, padded to 16 for the double, plus 8
  std::vector<std::byte> block(23);
  ScratchCarver small(block);
  small.take<float>(3);
  EXPECT_TRUE(small.take<double>(1).empty());
  EXPECT_FALSE(small.ok());
}

}  // namespace
}  // namespace dfgap::engine::detect
