#include "eval/pr_curve.h"

#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <gtest/gtest.h>

namespace dfgap {
namespace {

TEST(PrCurve, DrawsTheCurvesOnAWhiteCanvas) {
  const std::vector<PrCurve> curves{{0.5, {0.5, 1.0}, {1.0, 0.5}}, {0.75, {0.5}, {0.5}}};
  const cv::Mat img = draw_pr_curve("hinge_door (seen)  AP50 75.00", curves);
  ASSERT_EQ(img.type(), CV_8UC3);
  EXPECT_EQ(img.cols, 640);
  // The first curve (blue-ish BGR 180, 105, 30) is drawn; the canvas is mostly white.
  cv::Mat blue;
  cv::inRange(img, cv::Scalar(150, 80, 0), cv::Scalar(210, 130, 60), blue);
  EXPECT_GT(cv::countNonZero(blue), 100);
  cv::Mat white;
  cv::inRange(img, cv::Scalar(255, 255, 255), cv::Scalar(255, 255, 255), white);
  EXPECT_GT(cv::countNonZero(white), img.total() / 2);
}

TEST(PrCurve, WritesOnePngPerGroupAndClassWithGroundTruth) {
  EvaluationResult r;
  r.seen.name = "seen";
  r.unseen.name = "unseen";
  r.all.name = "all";
  r.seen.num_views = 1;  // unseen and all have no views: nothing for them
  ClassResult& door = r.seen.classes[static_cast<int>(PartClass::kHingeDoor)];
  door.ap.fill(1.0);
  door.curves = {{0.5, {1.0}, {1.0}}, {0.75, {1.0}, {1.0}}};
  const auto dir = std::filesystem::temp_directory_path() / "dfgap_pr_curve_test";
  std::filesystem::remove_all(dir);
  ASSERT_TRUE(write_pr_curves(r, dir).ok());
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files.push_back(e.path().filename().string());
  EXPECT_EQ(files, std::vector<std::string>{"seen_hinge_door.png"});
  EXPECT_FALSE(cv::imread((dir / "seen_hinge_door.png").string()).empty());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace dfgap
