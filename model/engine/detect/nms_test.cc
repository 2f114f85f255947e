#include "model/engine/detect/nms.h"

#include <algorithm>
#include <numeric>
#include <vector>

#include <gtest/gtest.h>

#include "model/engine/detect/test_fixture.h"

namespace dfgap::engine::detect {
namespace {

using testing::Fixture;

struct Buffers {
  explicit Buffers(size_t n) : order(n), suppressed(n), shifted(n), keep(n) {}
  NmsScratch scratch() { return {order, suppressed, shifted}; }
  std::vector<int32_t> order;
  std::vector<uint8_t> suppressed;
  std::vector<Box> shifted;
  std::vector<int32_t> keep;
};

std::vector<int32_t> run_nms(const std::vector<Box>& boxes, const std::vector<float>& scores,
                             double iou, size_t capacity) {
  Buffers b(boxes.size());
  b.keep.resize(capacity);
  const int n = nms(boxes, scores, iou, b.scratch(), b.keep);
  EXPECT_GE(n, 0);
  return {b.keep.begin(), b.keep.begin() + std::max(n, 0)};
}

std::vector<int32_t> run_batched(const std::vector<Box>& boxes, const std::vector<float>& scores,
                                 const std::vector<int32_t>& groups, double iou) {
  Buffers b(boxes.size());
  const int n = batched_nms(boxes, scores, groups, iou, b.scratch(), b.keep);
  EXPECT_GE(n, 0);
  return {b.keep.begin(), b.keep.begin() + std::max(n, 0)};
}

// torchvision.ops.nms and batched_nms on clustered boxes with distinct scores: 300 boxes take
// batched_nms' coordinate-offset path, 1500 its per-group path.
TEST(DetectNms, MatchesTorchvision) {
  Fixture fx("nms");
  for (const std::string tag : {"trick", "vanilla"}) {
    const std::vector<Box> boxes = fx.boxes(tag + "_boxes");
    const std::vector<float> scores = fx.f(tag + "_scores");
    EXPECT_EQ(run_nms(boxes, scores, 0.5, boxes.size()), fx.ints(tag + "_keep")) << tag;
    EXPECT_EQ(run_batched(boxes, scores, fx.ints(tag + "_groups"), 0.7),
              fx.ints(tag + "_batched_keep"))
        << tag;
  }
}

// Equal scores are visited by index (the stable sort of torchvision's kernel): of two
// overlapping boxes of score 0.9 the lower index is kept.
TEST(DetectNms, TiesKeepTheLowerIndexAsTorchvision) {
  Fixture fx("nms");
  EXPECT_EQ(run_nms(fx.boxes("tie_boxes"), fx.f("tie_scores"), 0.5, 6), fx.ints("tie_keep"));
}

// IoU exactly 0.5 at threshold 0.5 does not suppress (strictly greater does).
TEST(DetectNms, IouAtTheThresholdKeeps) {
  Fixture fx("nms");
  EXPECT_EQ(run_nms(fx.boxes("edge_boxes"), fx.f("edge_scores"), 0.5, 3), fx.ints("edge_keep"));
}

TEST(DetectNms, CapacityKeepsTheHighestScoringPrefix) {
  Fixture fx("nms");
  const std::vector<Box> boxes = fx.boxes("trick_boxes");
  const std::vector<float> scores = fx.f("trick_scores");
  const std::vector<int32_t> full = fx.ints("trick_keep");
  EXPECT_EQ(run_nms(boxes, scores, 0.5, 10), std::vector<int32_t>(full.begin(), full.begin() + 10));
}

TEST(DetectNms, EmptyInputAndShortScratch) {
  Buffers b(4);
  EXPECT_EQ(nms({}, {}, 0.5, b.scratch(), b.keep), 0);
  EXPECT_EQ(batched_nms({}, {}, {}, 0.5, b.scratch(), b.keep), 0);
  const std::vector<Box> boxes(5, Box{0, 0, 1, 1});
  const std::vector<float> scores(5, 1.0f);
  const std::vector<int32_t> groups(5, 0);
  EXPECT_EQ(nms(boxes, scores, 0.5, b.scratch(), b.keep), -1);
  EXPECT_EQ(batched_nms(boxes, scores, groups, 0.5, b.scratch(), b.keep), -1);
}

TEST(DetectNms, GroupsDoNotSuppressEachOther) {
  const std::vector<Box> boxes{{0, 0, 10, 10}, {0, 0, 10, 10}, {0, 0, 10, 10}};
  const std::vector<float> scores{0.5f, 0.9f, 0.7f};
  EXPECT_EQ(run_batched(boxes, scores, {0, 1, 0}, 0.5), (std::vector<int32_t>{1, 2}));
}

TEST(DetectTopK, DescendingWithTiesByIndex) {
  const std::vector<float> scores{0.3f, 0.9f, 0.9f, 0.1f, 0.9f, 0.5f};
  std::vector<int32_t> index(scores.size());
  ASSERT_EQ(top_k(scores, 4, index), 4);
  EXPECT_EQ(std::vector<int32_t>(index.begin(), index.begin() + 4), (std::vector<int32_t>{1, 2, 4, 5}));
  EXPECT_EQ(top_k(scores, 100, index), 6);  // more asked than there are: all, sorted
  EXPECT_EQ(index, (std::vector<int32_t>{1, 2, 4, 5, 0, 3}));
  std::vector<int32_t> short_index(3);
  EXPECT_EQ(top_k(scores, 2, short_index), 0);
}

}  // namespace
}  // namespace dfgap::engine::detect
