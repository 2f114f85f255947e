#include "eval/overlay.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include <Eigen/Geometry>

namespace dfgap {
namespace {

constexpr int kSide = 64;
const cv::Vec3b kGrey(100, 100, 100);
const cv::Vec3b kRed(255, 0, 0), kGreen(0, 255, 0), kBlue(0, 0, 255);

// A 64x64 camera looking down +z; the principal point on a pixel centre so the origin of a part at
// (0, 0, z) projects exactly onto pixel (32, 32).
CameraModel camera() {
  CameraModel c;
  c.width = c.height = kSide;
  c.K << 60, 0, 32, 0, 60, 32, 0, 0, 1;
  return c;
}

cv::Mat grey() { return cv::Mat(kSide, kSide, CV_8UC3, cv::Scalar(100, 100, 100)); }

cv::Mat square_mask(int x0, int y0, int x1, int y1) {
  cv::Mat m = cv::Mat::zeros(kSide, kSide, CV_8U);
  m(cv::Rect(x0, y0, x1 - x0, y1 - y0)).setTo(1);
  return m;
}

bool is_axis_colour(const cv::Vec3b& c) { return c == kRed || c == kGreen || c == kBlue; }

int changed_pixels(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  return cv::countNonZero(diff.reshape(1));
}

TEST(Overlay, MaskedPixelsChangeAndFarPixelsDoNot) {
  cv::Mat img = grey();
  OverlayPart p;
  p.cls = PartClass::kSliderDrawer;
  p.score = 0.87f;
  p.mask = square_mask(20, 24, 44, 48);
  OverlayStyle style;
  draw_overlay(img, camera(), std::span<const OverlayPart>(&p, 1), style);
  const cv::Vec3b col = part_class_color(PartClass::kSliderDrawer);
  const cv::Vec3b inside = img.at<cv::Vec3b>(36, 32);
  EXPECT_NE(inside, kGrey);
  for (int c = 0; c < 3; ++c)  // blended towards the class colour
    EXPECT_NEAR(inside[c], (1 - style.mask_alpha) * 100 + style.mask_alpha * col[c], 1.0) << c;
  EXPECT_EQ(img.at<cv::Vec3b>(24, 32), col);  // the contour, in the class colour
  for (const auto& [x, y] : std::vector<std::pair<int, int>>{{62, 62}, {1, 62}, {62, 1}, {10, 40}})
    EXPECT_EQ(img.at<cv::Vec3b>(y, x), kGrey) << x << "," << y;
  // The label sits just above the mask's top-left corner.
  cv::Mat no_label = grey();
  style.labels = false;
  draw_overlay(no_label, camera(), std::span<const OverlayPart>(&p, 1), style);
  EXPECT_GT(changed_pixels(img(cv::Rect(20, 0, 44, 24)), no_label(cv::Rect(20, 0, 44, 24))), 20);
  EXPECT_EQ(changed_pixels(img(cv::Rect(0, 50, 64, 14)), no_label(cv::Rect(0, 50, 64, 14))), 0);
}

TEST(Overlay, ProjectedOriginGetsAnAxisColour) {
  cv::Mat img = grey();
  OverlayPart p;
  p.cls = PartClass::kHingeDoor;
  p.pose = PartPose{Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 1)};
  p.size = Eigen::Vector3d(0.2, 0.1, 0.1);  // axis length 0.5 * 0.2 = 0.1 m = 6 px at 1 m
  OverlayStyle style;
  style.boxes = false;
  style.labels = false;
  draw_overlay(img, camera(), std::span<const OverlayPart>(&p, 1), style);
  EXPECT_TRUE(is_axis_colour(img.at<cv::Vec3b>(32, 32))) << img.at<cv::Vec3b>(32, 32);
  EXPECT_EQ(img.at<cv::Vec3b>(32, 35), kRed);    // +x goes right
  EXPECT_EQ(img.at<cv::Vec3b>(35, 32), kGreen);  // +y goes down
  EXPECT_EQ(img.at<cv::Vec3b>(32, 45), kGrey);   // past the end of the x axis
  EXPECT_EQ(img.at<cv::Vec3b>(32, 20), kGrey);   // nothing to the left

  // A rotated frame: x now points down the image.
  cv::Mat rot = grey();
  p.pose->R = Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  draw_overlay(rot, camera(), std::span<const OverlayPart>(&p, 1), style);
  EXPECT_EQ(rot.at<cv::Vec3b>(35, 32), kRed);
  EXPECT_EQ(rot.at<cv::Vec3b>(32, 29), kGreen);
}

TEST(Overlay, BoxEdgesAreDrawn) {
  cv::Mat img = grey();
  OverlayPart p;
  p.cls = PartClass::kSliderLid;
  p.pose = PartPose{Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 1)};
  p.size = Eigen::Vector3d(0.4, 0.4, 0.01);  // front face corners at +-0.2 / 0.995 m
  OverlayStyle style;
  style.axes = false;
  style.labels = false;
  draw_overlay(img, camera(), std::span<const OverlayPart>(&p, 1), style);
  const cv::Vec3b col = part_class_color(PartClass::kSliderLid);
  // The -z face's top edge: y = 32 - 60 * 0.2 / 0.995 = 19.94.
  EXPECT_EQ(img.at<cv::Vec3b>(20, 32), col);
  EXPECT_EQ(img.at<cv::Vec3b>(32, 32), kGrey);  // the box is hollow
}

TEST(Overlay, GeometryBehindTheCameraDrawsNothing) {
  const cv::Mat before = grey();
  cv::Mat img = before.clone();
  OverlayPart p;
  p.cls = PartClass::kHingeKnob;
  p.pose = PartPose{Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.01, 0.02, -1)};
  p.size = Eigen::Vector3d(0.3, 0.3, 0.3);
  draw_overlay(img, camera(), std::span<const OverlayPart>(&p, 1));
  EXPECT_EQ(changed_pixels(img, before), 0);

  // An x axis pointing back through the camera plane (45 deg towards -z from a part 5 cm in
  // front) is clipped at the near plane and runs off to the right; projected naively its tip
  // would land mirrored on the left.
  img = before.clone();
  p.pose = PartPose{Eigen::AngleAxisd(std::numbers::pi / 4, Eigen::Vector3d::UnitY()).toRotationMatrix(),
                    Eigen::Vector3d(0, 0, 0.05)};
  p.size = Eigen::Vector3d(0.3, 0.0, 0.0);  // axes 0.15 m
  OverlayStyle style;
  style.boxes = false;
  style.labels = false;
  draw_overlay(img, camera(), std::span<const OverlayPart>(&p, 1), style);
  EXPECT_TRUE(is_axis_colour(img.at<cv::Vec3b>(32, 50)));
  for (int x = 0; x < 29; ++x) EXPECT_EQ(img.at<cv::Vec3b>(32, x), kGrey) << x;
}

TEST(Overlay, IgnoresBadInputs) {
  cv::Mat img = grey();
  const cv::Mat before = img.clone();
  OverlayPart p;
  p.mask = cv::Mat::ones(10, 10, CV_8U);  // wrong size
  p.pose = PartPose{Eigen::Matrix3d::Constant(NAN), Eigen::Vector3d(0, 0, 1)};
  OverlayStyle style;
  style.labels = false;
  draw_overlay(img, camera(), std::span<const OverlayPart>(&p, 1), style);
  EXPECT_EQ(changed_pixels(img, before), 0);
  cv::Mat gray_img(kSide, kSide, CV_8U, cv::Scalar(7));
  p.mask = square_mask(0, 0, 64, 64);
  draw_overlay(gray_img, camera(), std::span<const OverlayPart>(&p, 1));
  EXPECT_EQ(cv::countNonZero(gray_img != 7), 0);
}

TEST(Overlay, PaletteIsDistinct) {
  for (int i = 0; i < kNumPartClasses; ++i)
    for (int j = i + 1; j < kNumPartClasses; ++j) {
      const cv::Vec3i a = part_class_color(static_cast<PartClass>(i));
      const cv::Vec3i b = part_class_color(static_cast<PartClass>(j));
      EXPECT_GT(cv::norm(a - b, cv::NORM_L1), 60) << i << " vs " << j;
    }
}

TEST(Overlay, PartsFromGroundTruth) {
  View v;
  v.meta.camera = camera();
  v.meta.camera.cam_to_world = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix();
  v.meta.camera.position = Eigen::Vector3d(0.1, 0.2, -2);
  v.rgb = grey();
  v.instance = cv::Mat(kSide, kSide, CV_32S, cv::Scalar(kPixelBackground));
  v.instance(cv::Rect(10, 10, 8, 6)).setTo(4);
  v.instance(cv::Rect(30, 30, 5, 5)).setTo(kPixelObjectBody);
  PartAnnotation a;
  a.link_name = "link_4";
  a.instance_id = 4;
  a.cls = PartClass::kHingeLid;
  a.R_world = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  a.T_world = Eigen::Vector3d(0.2, -0.1, 0.3);
  a.S = Eigen::Vector3d(0.3, 0.2, 0.05);
  v.parts.push_back(a);
  const auto parts = overlay_parts_from_view(v);
  ASSERT_EQ(parts.size(), 1u);
  EXPECT_EQ(parts[0].cls, PartClass::kHingeLid);
  EXPECT_EQ(parts[0].mask.type(), CV_8UC1);
  EXPECT_EQ(cv::countNonZero(parts[0].mask), 48);
  double lo = 0, hi = 0;
  cv::minMaxLoc(parts[0].mask, &lo, &hi);
  EXPECT_EQ(hi, 1.0);
  ASSERT_TRUE(parts[0].pose && parts[0].size);
  const PartPose expect = a.pose_in(v.meta.camera);
  EXPECT_TRUE(parts[0].pose->R.isApprox(expect.R));
  EXPECT_TRUE(parts[0].pose->t.isApprox(expect.t));
  EXPECT_TRUE(parts[0].size->isApprox(a.S));

  v.instance.release();  // read without segmentation: no masks, poses still there
  const auto no_seg = overlay_parts_from_view(v);
  EXPECT_TRUE(no_seg[0].mask.empty());
  EXPECT_TRUE(no_seg[0].pose.has_value());
}

}  // namespace
}  // namespace dfgap
