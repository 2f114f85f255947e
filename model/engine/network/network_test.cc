#include "model/engine/network/network.h"

#include <cstring>

#include <gtest/gtest.h>

#include "model/engine/graph/golden.h"

namespace dfgap::engine::network {
namespace {

Result<WeightBlock> shipped(bool segmentation, bool pose) {
  Result<ModelFile> file = ModelFile::open(graph::testing::weights_path());
  if (!file) return file.error();
  return load_weights(std::move(*file), segmentation, pose);
}

// Runs the graph on a fixed ramp and returns the detection scores it left (count first).
std::vector<float> ramp_scores(const SegmentationGraph& net) {
  const Tensor& image = net.graph.tensor(net.features.image);
  float* px = image.as<float>();
  for (int64_t i = 0; i < image.shape.elements(); ++i) px[i] = static_cast<float>(i % 251) / 250.0f;
  EXPECT_TRUE(net.graph.run().ok());
  const int32_t n = *net.graph.tensor(net.detections.count).as<const int32_t>();
  const float* s = net.graph.tensor(net.detections.scores).as<const float>();
  std::vector<float> out{static_cast<float>(n)};
  out.insert(out.end(), s, s + n);
  return out;
}

// The product graph keeps only what the application reads, so its arena is smaller than the
// tests' one with every stage output alive; both compute the same detections.
TEST(Network, ProductGraphKeepsLessAndDetectsTheSame) {
  Result<WeightBlock> w = shipped(true, false);
  ASSERT_TRUE(w.ok()) << w.error().message;
  SegmentationOptions product;
  product.part_masks = graph::PartMaskOptions{};
  SegmentationOptions everything = product;
  everything.keep_intermediates = true;
  Result<SegmentationGraph> a = build_segmentation(*w, product);
  ASSERT_TRUE(a.ok()) << a.error().message;
  Result<SegmentationGraph> b = build_segmentation(*w, everything);
  ASSERT_TRUE(b.ok()) << b.error().message;
  EXPECT_LT(a->graph.plan().arena_bytes, b->graph.plan().arena_bytes);
  ASSERT_TRUE(a->parts.has_value());
  EXPECT_EQ(ramp_scores(*a), ramp_scores(*b));
}

TEST(Network, WithoutPartMasksStopsAtTheMaskProbabilities) {
  Result<WeightBlock> w = shipped(true, false);
  ASSERT_TRUE(w.ok()) << w.error().message;
  Result<SegmentationGraph> net = build_segmentation(*w, {});
  ASSERT_TRUE(net.ok()) << net.error().message;
  EXPECT_FALSE(net->parts.has_value());
  EXPECT_EQ(net->graph.tensor(net->mask_probs).shape.rank, 3);
}

// From a camera the graph's inputs are the frame and its masks; without one, the crops.
TEST(Network, PoseFromTheFrameOrFromCrops) {
  Result<WeightBlock> w = shipped(false, true);
  ASSERT_TRUE(w.ok()) << w.error().message;
  PoseOptions from_crops;
  from_crops.max_parts = 2;
  Result<PoseGraph> crops = build_pose(*w, from_crops);
  ASSERT_TRUE(crops.ok()) << crops.error().message;
  EXPECT_FALSE(crops->frame.has_value());
  EXPECT_EQ(crops->graph.tensor(crops->inputs.crops).shape[0], 2);

  PoseOptions from_frame = from_crops;
  from_frame.camera = graph::CameraIntrinsics{64, 48, 60.0, 60.0, 32.0, 24.0};
  Result<PoseGraph> frame = build_pose(*w, from_frame);
  ASSERT_TRUE(frame.ok()) << frame.error().message;
  ASSERT_TRUE(frame->frame.has_value());
  EXPECT_EQ(frame->graph.tensor(frame->frame->masks).shape, (Shape{2, 48, 64}));
}

TEST(Network, BadRequestsAreRefusedWithTheReason) {
  Result<WeightBlock> w = shipped(false, true);
  ASSERT_TRUE(w.ok()) << w.error().message;
  PoseOptions none;
  none.max_parts = 0;
  Result<PoseGraph> p = build_pose(*w, none);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.error().message.find("at least one part"), std::string::npos) << p.error().message;
  PoseOptions blind;
  blind.camera = graph::CameraIntrinsics{64, 48, 0.0, 0.0, 32.0, 24.0};
  p = build_pose(*w, blind);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.error().message.find("focal lengths"), std::string::npos) << p.error().message;
}

}  // namespace
}  // namespace dfgap::engine::network
