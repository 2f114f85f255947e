// The pose stage's calibration frames: a split's ground-truth parts, the segmentation's own part
// masks on a frame, and writing a frame into the pose network's inputs.
#include "quantize/part_frames.h"

#include <algorithm>
#include <string>

#include <gtest/gtest.h>

#include "model/engine/test_scripts.h"

namespace dfgap::quantize {
namespace {

namespace ts = engine::test_scripts;

std::string split() { return ts::source_dir() + "/tests/fixtures/tiny/test-seen"; }

void expect_valid(const PartFrame& f, int width, int height, int max_parts) {
  const size_t pixels = size_t(width) * height;
  EXPECT_EQ(f.image.size(), pixels * 3);
  EXPECT_LE(f.parts(), max_parts);
  ASSERT_EQ(f.masks.size(), pixels * size_t(f.parts()));
  for (int p = 0; p < f.parts(); ++p) {
    EXPECT_GE(f.classes[size_t(p)], 0);
    EXPECT_LT(f.classes[size_t(p)], 9);
    const uint8_t* m = f.masks.data() + size_t(p) * pixels;
    EXPECT_TRUE(std::all_of(m, m + pixels, [](uint8_t v) { return v == 0 || v == 255; }));
    EXPECT_GT(std::count(m, m + pixels, uint8_t{255}), 0) << "part " << p << " has an empty mask";
  }
}

TEST(GroundTruthPartFrames, ReadTheVisiblePartsOfEachView) {
  Result<PartFrames> frames = ground_truth_part_frames(split(), 16, 8);
  ASSERT_TRUE(frames.ok()) << frames.error().message;
  ASSERT_EQ(frames->frames.size(), 2u);  // the fixture split's views
  EXPECT_EQ(frames->camera.width, 320);
  EXPECT_EQ(frames->camera.height, 320);
  EXPECT_NEAR(frames->camera.fx, 507.455, 1e-3);  // the views' metafile
  int parts = 0;
  for (const PartFrame& f : frames->frames) {
    expect_valid(f, 320, 320, 16);
    parts += f.parts();
  }
  EXPECT_GT(parts, 0);
  Result<PartFrames> capped = ground_truth_part_frames(split(), 1, 1);
  ASSERT_TRUE(capped.ok()) << capped.error().message;
  ASSERT_EQ(capped->frames.size(), 1u);
  EXPECT_EQ(capped->frames[0].parts(), 1);
}

TEST(GroundTruthPartFrames, RefuseWhatIsNotASplit) {
  EXPECT_FALSE(ground_truth_part_frames(ts::source_dir() + "/no/such/split", 16, 4).ok());
}

TEST(SegmentedPartFrame, UsesTheSegmentationsPastedMasks) {
  Result<std::vector<RgbFrame>> rgb = load_calibration_rgb(split(), 1);
  ASSERT_TRUE(rgb.ok()) << rgb.error().message;
  const RgbFrame& frame = rgb->front();
  Result<FloatNetwork> plain = build_float_network(ts::shipped_model(), nullptr);
  ASSERT_TRUE(plain.ok()) << plain.error().message;
  EXPECT_FALSE(segmented_part_frame(*plain, frame).ok()) << "built without part masks";
  const engine::graph::PartMaskOptions options{4, frame.height, frame.width};
  Result<FloatNetwork> seg = build_float_network(ts::shipped_model(), nullptr, false, &options);
  ASSERT_TRUE(seg.ok()) << seg.error().message;
  Result<PartFrame> f = segmented_part_frame(*seg, frame);
  ASSERT_TRUE(f.ok()) << f.error().message;
  expect_valid(*f, frame.width, frame.height, 4);
  EXPECT_EQ(f->parts(), *seg->graph.tensor(seg->part_masks->count).as<const int32_t>());
  RgbFrame smaller{frame.width / 2, frame.height / 2,
                   std::vector<unsigned char>(size_t(frame.width / 2) * (frame.height / 2) * 3)};
  EXPECT_FALSE(segmented_part_frame(*seg, smaller).ok()) << "a frame of another size than the masks";
}

TEST(FeedPartFrame, WritesTheInputsAndRefusesAnotherCamerasFrame) {
  Result<PartFrames> frames = ground_truth_part_frames(split(), 16, 1);
  ASSERT_TRUE(frames.ok()) << frames.error().message;
  Result<PoseNetwork> net = build_pose_network(ts::shipped_model(), nullptr, frames->camera, 2);
  ASSERT_TRUE(net.ok()) << net.error().message;
  const PartFrame& f = frames->frames[0];
  ASSERT_TRUE(feed_part_frame(*net, f).ok());
  EXPECT_EQ(*net->graph.tensor(net->inputs.count).as<const int32_t>(), std::min(f.parts(), 2));
  EXPECT_EQ(net->graph.tensor(net->inputs.classes).as<const int32_t>()[0], f.classes[0]);
  EXPECT_FALSE(net->layers.empty());
  PartFrame wrong = f;
  wrong.image.resize(wrong.image.size() / 2);
  EXPECT_FALSE(feed_part_frame(*net, wrong).ok());
  EXPECT_FALSE(build_pose_network(ts::shipped_model(), nullptr, {}, 2).ok()) << "a camera without a size";
}

}  // namespace
}  // namespace dfgap::quantize
