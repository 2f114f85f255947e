// The builder's bookkeeping on small graphs (lifetimes, in-place steps, errors) and the layers'
// setup errors on the shipped model; no golden tensors needed.
#include "model/engine/graph/graph.h"

#include <gtest/gtest.h>

#include "model/engine/aligned_block.h"
#include "model/engine/graph/golden.h"
#include "model/engine/graph/box_head.h"
#include "model/engine/graph/layers.h"
#include "model/engine/graph/mask_head.h"
#include "model/engine/graph/part_masks.h"
#include "model/engine/graph/segmentation.h"
#include "model/engine/ops/elementwise.h"

namespace dfgap::engine::graph {
namespace {

Step copy_step(TensorId from, TensorId to) {
  return [=](std::span<const Tensor> v) {
    const Tensor &a = v[static_cast<size_t>(from)], &b = v[static_cast<size_t>(to)];
    for (int64_t i = 0; i < a.shape.elements(); ++i) b.as<float>()[i] = a.as<const float>()[i] + 1.0f;
    return Status::Ok();
  };
}

// x -> y -> z -> w, each read only by the next step: two buffers suffice (x, z and y, w share).
TEST(GraphBuilder, ChainNeedsTwoBuffers) {
  GraphBuilder b;
  const Shape s{1, 8, 8, 4};
  const TensorId x = b.input("x", s);
  TensorId prev = x;
  for (const char* name : {"y", "z", "w"}) {
    const TensorId t = b.tensor(name, s);
    b.step(name, {prev}, {t}, copy_step(prev, t));
    prev = t;
  }
  b.output(prev);
  Result<Graph> g = b.build(16, 0);
  ASSERT_TRUE(g.ok()) << g.error().message;
  EXPECT_EQ(g->plan().arena_bytes, 2 * align_up(s.elements() * sizeof(float) + 16));
  float* in = g->tensor(x).as<float>();
  for (int64_t i = 0; i < s.elements(); ++i) in[i] = static_cast<float>(i);
  ASSERT_TRUE(g->run().ok());
  for (int64_t i = 0; i < s.elements(); ++i) ASSERT_EQ(g->tensor(prev).as<const float>()[i], static_cast<float>(i) + 3);
}

// An in-place step extends its tensor's life; a skip read later keeps its input alive.
TEST(GraphBuilder, SkipKeepsItsSourceAlive) {
  GraphBuilder b;
  const Shape s{1, 4, 4, 2};
  const TensorId x = b.input("x", s);
  const TensorId y = b.tensor("y", s);
  b.step("y", {x}, {y}, copy_step(x, y));
  const TensorId z = b.tensor("z", s);
  b.step("z", {y}, {z}, copy_step(y, z));
  b.step("z += x", {z, x}, {z}, [=](std::span<const Tensor> v) {
    return ops::add_ref(v[static_cast<size_t>(z)], v[static_cast<size_t>(x)], v[static_cast<size_t>(z)]);
  });
  b.output(z);
  Result<Graph> g = b.build(0, 0);
  ASSERT_TRUE(g.ok()) << g.error().message;
  EXPECT_NE(g->tensor(x).data, g->tensor(z).data);
  float* in = g->tensor(x).as<float>();
  for (int64_t i = 0; i < s.elements(); ++i) in[i] = 1.0f;
  ASSERT_TRUE(g->run().ok());
  for (int64_t i = 0; i < s.elements(); ++i) ASSERT_EQ(g->tensor(z).as<const float>()[i], 4.0f);  // (1+1+1) + 1
}

TEST(GraphBuilder, RunNamesTheFailingStep) {
  GraphBuilder b;
  const TensorId x = b.input("x", Shape{4});
  b.step("refuses", {x}, {x}, [](std::span<const Tensor>) -> Status { return Error{"no"}; });
  b.step("never", {x}, {x}, [](std::span<const Tensor>) -> Status {
    ADD_FAILURE() << "ran after a failed step";
    return Status::Ok();
  });
  Result<Graph> g = b.build(0, 0);
  ASSERT_TRUE(g.ok());
  const Status s = g->run();
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().message, "refuses: no");
}

TEST(GraphBuilder, StepAtBuildErrorNamesTheStep) {
  GraphBuilder b;
  const TensorId x = b.input("x", Shape{4});
  b.step_at_build("late", {x}, {x}, [](std::span<const Tensor>) -> Result<Step> { return Error{"cannot"}; });
  Result<Graph> g = b.build(0, 0);
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.error().message, "late: cannot");
}

class GraphLayers : public ::testing::Test {
 protected:
  void SetUp() override {
    Result<ModelFile> file = ModelFile::open(testing::weights_path());
    ASSERT_TRUE(file.ok()) << file.error().message;
    convs_ = conv_weight_names(*file, kSegmentationConvModules);
    Result<WeightBlock> w = WeightBlock::load(std::move(*file), convs_);
    ASSERT_TRUE(w.ok()) << w.error().message;
    weights_ = std::make_unique<WeightBlock>(std::move(*w));
  }
  std::vector<std::string> convs_;
  std::unique_ptr<WeightBlock> weights_;
};

// The mask predictor's ConvTranspose2d (IOHW) must not be transposed as a Conv2d.
TEST_F(GraphLayers, ConvNamesStayInsideTheirModules) {
  EXPECT_FALSE(convs_.empty());
  for (const std::string& n : convs_) EXPECT_EQ(n.find("roi_heads"), std::string::npos) << n;
  EXPECT_NE(std::find(convs_.begin(), convs_.end(), "seg.backbone.lo2_enc.dw.weight"), convs_.end());
}

TEST_F(GraphLayers, ErrorsNameTheWeight) {
  GraphBuilder b;
  Layers l{b, *weights_};
  const TensorId x = b.input("x", Shape{1, 16, 16, 3});
  Result<TensorId> missing = l.conv("seg.backbone.nope", "", x, {});
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("seg.backbone.nope.weight"), std::string::npos) << missing.error().message;
  // conv2 expects 16 input channels, not 3.
  Result<TensorId> wrong = l.conv("seg.backbone.conv2.0", "seg.backbone.conv2.1", x, {});
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.error().message.find("seg.backbone.conv2.0"), std::string::npos) << wrong.error().message;
  Result<TensorId> linear = l.linear("seg.backbone.lo2_enc.fc_h1", x);
  ASSERT_FALSE(linear.ok());
  EXPECT_NE(linear.error().message.find("fc_h1"), std::string::npos) << linear.error().message;
}

TEST_F(GraphLayers, BadConfigIsRefused) {
  GraphBuilder b;
  Layers l{b, *weights_};
  Result<SegmentationFeatures> f = add_segmentation_features(l, nlohmann::json{{"image_size", 100}, {"norm_eps", 1e-3}});
  ASSERT_FALSE(f.ok());
  EXPECT_NE(f.error().message.find("multiple of 32"), std::string::npos) << f.error().message;
}

// The heads' conv list takes the mask head's Conv2d's and the 1x1 logits, never conv5_mask.
TEST_F(GraphLayers, DetectionConvNamesLeaveTheTransposedConv) {
  Result<ModelFile> file = ModelFile::open(testing::weights_path());
  ASSERT_TRUE(file.ok()) << file.error().message;
  const std::vector<std::string> names = conv_weight_names(*file, kDetectionConvModules);
  EXPECT_NE(std::find(names.begin(), names.end(), "seg.roi_heads.mask_head.0.0.weight"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "seg.roi_heads.mask_predictor.mask_fcn_logits.weight"), names.end());
  for (const std::string& n : names) EXPECT_EQ(n.find("conv5_mask"), std::string::npos) << n;
}

// A pyramid of other channels than the model's is refused at setup, naming fc6; so are a config
// without detections_per_image and a part count of zero.
TEST_F(GraphLayers, HeadsRefuseWhatTheModelCannotTake) {
  GraphBuilder b;
  Layers l{b, *weights_};
  const TensorId levels[] = {b.input("p2", Shape{1, 64, 64, 32}), b.input("p3", Shape{1, 32, 32, 32}),
                             b.input("p4", Shape{1, 16, 16, 32})};
  RpnOutputs rpn{b.input("proposals", Shape{200, 4}), b.input("scores", Shape{200}), b.input("count", Shape{1})};
  const nlohmann::json seg{{"image_size", 256}, {"score_threshold", 0.05}, {"detections_per_image", 48}};
  Result<Detections> wrong = add_box_head(l, seg, levels, rpn);
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.error().message.find("fc6"), std::string::npos) << wrong.error().message;
  Result<Detections> no_max = add_box_head(l, nlohmann::json{{"image_size", 256}, {"score_threshold", 0.05}}, levels, rpn);
  ASSERT_FALSE(no_max.ok());
  EXPECT_NE(no_max.error().message.find("detections_per_image"), std::string::npos) << no_max.error().message;
  Detections det{b.input("boxes", Shape{48, 4}), b.input("det scores", Shape{48}), b.input("labels", Shape{48}),
                 b.input("det count", Shape{1})};
  PartMaskOptions none;
  none.max_parts = 0;
  Result<PartMasks> parts = add_part_masks(l, 256, det, b.input("probs", Shape{48, 28, 28}), none);
  ASSERT_FALSE(parts.ok());
  EXPECT_NE(parts.error().message.find("max_parts"), std::string::npos) << parts.error().message;
}

}  // namespace
}  // namespace dfgap::engine::graph
