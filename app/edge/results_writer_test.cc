#include "app/edge/results_writer.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "eval/prediction.h"

namespace dfgap::edge {
namespace {

FrameResult frame() {
  FrameResult r = make_frame_result(6, 4, 2);
  r.count = 2;
  for (int y = 1; y < 3; ++y)
    for (int x = 2; x < 5; ++x) r.masks[size_t(y * 6 + x)] = 255;
  r.masks[24 + 0] = 255;  // part 1: the top-left pixel
  r.parts[0].part_class = 3;
  r.parts[0].score = 0.75f;
  r.parts[0].has_pose = true;
  r.parts[0].rotation = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  r.parts[0].translation = {0.5f, 0.25f, 2.f};
  r.parts[0].sigma_rotation_deg = 4.5f;
  r.parts[0].sigma_translation_m = 0.125f;
  r.parts[1].part_class = 8;
  r.parts[1].score = 0.25f;
  return r;
}

// What the evaluator reads back is what the loop found.
TEST(ResultsWriter, LineIsTheEvaluatorsFormat) {
  const std::string line = prediction_line("Box_1_0_0", frame());
  auto views = parse_predictions(line, "t.jsonl");
  ASSERT_TRUE(views.ok()) << views.error().message;
  ASSERT_EQ(views->size(), 1u);
  const ViewPrediction& v = (*views)[0];
  EXPECT_EQ(v.name, "Box_1_0_0");
  ASSERT_EQ(v.parts.size(), 2u);
  EXPECT_EQ(v.parts[0].cls, PartClass::kHingeDoor);
  EXPECT_DOUBLE_EQ(v.parts[0].score, 0.75);
  const cv::Mat m = *rle_decode(v.parts[0].mask);
  EXPECT_EQ(cv::countNonZero(m), 6);
  EXPECT_NE(m.at<uint8_t>(1, 2), 0);
  ASSERT_TRUE(v.parts[0].pose.has_value());
  EXPECT_DOUBLE_EQ(v.parts[0].pose->t.z(), 2.0);
  EXPECT_DOUBLE_EQ(v.parts[0].uncertainty["rotation_deg"].get<double>(), 4.5);
  EXPECT_DOUBLE_EQ(v.parts[0].uncertainty["translation_m"].get<double>(), 0.125);
  EXPECT_EQ(v.parts[1].cls, PartClass::kHingeHandle);
  EXPECT_FALSE(v.parts[1].pose.has_value());
  EXPECT_EQ(cv::countNonZero(*rle_decode(v.parts[1].mask)), 1);
}

TEST(ResultsWriter, FileAppearsOnCloseAndOverlaysAreWritten) {
  const auto dir = std::filesystem::temp_directory_path() / ("dfgap-edge-writer-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  auto w = ResultsWriter::open(dir / "p.jsonl");
  ASSERT_TRUE(w.ok()) << w.error().message;
  ASSERT_TRUE((*w)->write("a", frame()).ok());
  ASSERT_TRUE((*w)->write("b", frame()).ok());
  EXPECT_FALSE(std::filesystem::exists(dir / "p.jsonl"));
  ASSERT_TRUE((*w)->close().ok());
  auto views = read_predictions(dir / "p.jsonl");
  ASSERT_TRUE(views.ok()) << views.error().message;
  EXPECT_EQ(views->size(), 2u);
  ASSERT_TRUE(write_overlay(dir / "overlays", "a", frame(), std::array<double, 4>{10, 10, 3, 2}).ok());
  const cv::Mat png = cv::imread((dir / "overlays/a.png").string());
  EXPECT_EQ(png.cols, 6);
  EXPECT_EQ(png.rows, 4);
  std::filesystem::remove_all(dir);
}

TEST(ResultsWriter, UnwritablePathIsAnError) {
  auto w = ResultsWriter::open("/proc/dfgap-edge/p.jsonl");
  ASSERT_FALSE(w.ok());
  EXPECT_NE(w.error().message.find("/proc/dfgap-edge/p.jsonl.tmp"), std::string::npos) << w.error().message;
}

}  // namespace
}  // namespace dfgap::edge
