#include "dataset/view.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "common/json_fields.h"
#include "dataset/npz.h"

namespace fs = std::filesystem;

namespace dfgap {
namespace {

// A 6x4 view with one hinge_door instance, written by hand.
View small_view() {
  View v;
  v.meta.name = "Safe_7_0_1";
  v.meta.category = "Safe";
  v.meta.model_id = 7;
  v.meta.render_idx = 1;
  v.meta.camera.width = 6;
  v.meta.camera.height = 4;
  v.meta.camera.K << 10, 0, 2.5, 0, 10, 1.5, 0, 0, 1;
  v.meta.camera.cam_to_world = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  v.meta.camera.position = {-4, 0.5, 1};
  v.meta.joint_qpos = {{"joint_1", 0.25}};
  v.rgb = cv::Mat(4, 6, CV_8UC3, cv::Scalar(10, 20, 30));
  v.depth = cv::Mat(4, 6, CV_32F, cv::Scalar(0));
  v.semantic = cv::Mat(4, 6, CV_32S, cv::Scalar(kPixelBackground));
  v.instance = v.semantic.clone();
  for (int y = 1; y < 3; ++y)
    for (int x = 1; x < 4; ++x) {
      v.depth.at<float>(y, x) = 4.0f;
      v.semantic.at<int32_t>(y, x) = static_cast<int>(PartClass::kHingeDoor);
      v.instance.at<int32_t>(y, x) = 0;
    }
  v.semantic.at<int32_t>(3, 5) = v.instance.at<int32_t>(3, 5) = kPixelObjectBody;
  PartAnnotation p;
  p.link_name = "link_1";
  p.instance_id = 0;
  p.cls = PartClass::kHingeDoor;
  p.R_world = Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  p.T_world = {0.1, 0.2, 0.3};
  p.S = {0.5, 0.4, 0.05};
  const auto c = canonical_corners(p.S);
  for (int k = 0; k < 8; ++k) p.bbox_world[k] = p.R_world * c[k] + p.T_world;
  p.pixels = 6;
  v.parts.push_back(p);
  return v;
}

class ViewFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("dfgap_view_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    ASSERT_TRUE(write_view(dir_, small_view()));
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path file(const char* sub, const char* ext) { return dir_ / sub / (std::string("Safe_7_0_1") + ext); }
  void overwrite(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::trunc) << text; }
  std::string read_error() {
    auto v = read_view(dir_, "Safe_7_0_1");
    return v ? std::string("(read succeeded)") : v.error().message;
  }
  fs::path dir_;
};

TEST_F(ViewFiles, RoundTripsEveryField) {
  const View in = small_view();
  auto out = read_view(dir_, in.meta.name);
  ASSERT_TRUE(out) << out.error().message;
  EXPECT_EQ(out->meta.category, "Safe");
  EXPECT_EQ(out->meta.model_id, 7);
  EXPECT_EQ(out->meta.render_idx, 1);
  EXPECT_TRUE(out->meta.camera.K.isApprox(in.meta.camera.K));
  EXPECT_TRUE(out->meta.camera.cam_to_world.isApprox(in.meta.camera.cam_to_world));
  EXPECT_TRUE(out->meta.camera.position.isApprox(in.meta.camera.position));
  ASSERT_EQ(out->meta.joint_qpos.size(), 1u);
  EXPECT_DOUBLE_EQ(out->meta.joint_qpos[0].second, 0.25);
  EXPECT_EQ(cv::norm(out->rgb, in.rgb, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(out->depth, in.depth, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(out->instance, in.instance, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(out->semantic, in.semantic, cv::NORM_INF), 0.0);
  ASSERT_EQ(out->parts.size(), 1u);
  const auto& p = out->parts[0];
  EXPECT_EQ(p.cls, PartClass::kHingeDoor);
  EXPECT_TRUE(p.R_world.isApprox(in.parts[0].R_world, 1e-12));
  EXPECT_TRUE(p.S.isApprox(in.parts[0].S));
  EXPECT_TRUE(p.bbox_world[6].isApprox(in.parts[0].bbox_world[6]));
  EXPECT_EQ(p.pixels, 6);
  auto names = list_views(dir_);
  ASSERT_TRUE(names);  // no index.txt here: names come from rgb/
  EXPECT_EQ(*names, std::vector<std::string>{"Safe_7_0_1"});
}

TEST_F(ViewFiles, FilesUseGAPartNetConventions) {
  // pose_RTS_param.R is stored transposed (row vectors: bbox = corners @ R + T), as GAPartNet does.
  auto j = json::read_file(file("bbox", ".json"));
  ASSERT_TRUE(j);
  const auto& R = (*j)["bbox_pose_dict"]["link_1"]["pose_RTS_param"]["R"];
  const View in = small_view();
  EXPECT_DOUBLE_EQ(R[0][1].get<double>(), in.parts[0].R_world(1, 0));
  auto meta = json::read_file(file("metafile", ".json"));
  ASSERT_TRUE(meta);
  EXPECT_EQ((*meta)["camera_intrinsic"].size(), 9u);
  EXPECT_EQ((*meta)["world2camera_rotation"].size(), 9u);
  // The camera pose written in pose_camera is the world pose seen through the camera.
  const auto pc = in.parts[0].pose_in(in.meta.camera);
  const Eigen::Vector3d p_part(0.1, -0.2, 0.02);
  const Eigen::Vector3d via_world = in.meta.camera.world_to_camera(in.parts[0].R_world * p_part + in.parts[0].T_world);
  EXPECT_TRUE((pc.R * p_part + pc.t).isApprox(via_world, 1e-12));
}

TEST_F(ViewFiles, MissingFileIsNamed) {
  fs::remove(file("depth", ".npz"));
  EXPECT_NE(read_error().find("depth/Safe_7_0_1.npz"), std::string::npos) << read_error();
}

TEST_F(ViewFiles, TruncatedSegmentationIsNamed) {
  fs::resize_file(file("segmentation", ".npz"), 100);
  EXPECT_NE(read_error().find("segmentation/Safe_7_0_1.npz"), std::string::npos) << read_error();
}

TEST_F(ViewFiles, WrongShapeIsNamed) {
  ASSERT_TRUE(write_npz(file("depth", ".npz"), {{"depth_map", npy_from_mat(cv::Mat::zeros(5, 6, CV_32F))}}));
  const std::string e = read_error();
  EXPECT_NE(e.find("depth_map: shape 5x6, image is 4x6"), std::string::npos) << e;
}

TEST_F(ViewFiles, MalformedJsonIsNamed) {
  overwrite(file("metafile", ".json"), "{\"width\": 6,");
  EXPECT_NE(read_error().find("metafile/Safe_7_0_1.json: not valid JSON"), std::string::npos) << read_error();
  ASSERT_TRUE(write_view(dir_, small_view()));
  overwrite(file("metafile", ".json"), R"({"width": "six", "height": 4})");
  EXPECT_NE(read_error().find("field 'width' must be an integer"), std::string::npos) << read_error();
}

TEST_F(ViewFiles, BadPartFieldsAreNamed) {
  auto j = *json::read_file(file("bbox", ".json"));
  j["bbox_pose_dict"]["link_1"]["category_id"] = 12;
  overwrite(file("bbox", ".json"), j.dump());
  EXPECT_NE(read_error().find("category_id 12 is not a GAPart class"), std::string::npos) << read_error();
  j["bbox_pose_dict"]["link_1"]["category_id"] = 3;
  j["bbox_pose_dict"]["link_1"]["pose_RTS_param"]["R"] = {{1, 0, 0}, {0, 2, 0}, {0, 0, 1}};
  overwrite(file("bbox", ".json"), j.dump());
  EXPECT_NE(read_error().find("pose_RTS_param.R: not a rotation"), std::string::npos) << read_error();
  j["bbox_pose_dict"]["link_1"]["pose_RTS_param"]["R"] = {{1, 0, 0}, {0, 1, 0}};
  overwrite(file("bbox", ".json"), j.dump());
  EXPECT_NE(read_error().find("pose_RTS_param.R: expected 3 rows"), std::string::npos) << read_error();
}

TEST_F(ViewFiles, InstancePixelsWithoutAnnotationAreRefused) {
  View v = small_view();
  v.instance.at<int32_t>(0, 0) = 3;
  v.semantic.at<int32_t>(0, 0) = 3;
  ASSERT_TRUE(write_view(dir_, v));
  EXPECT_NE(read_error().find("has instance 3 which bbox/Safe_7_0_1.json lacks"), std::string::npos) << read_error();
}

}  // namespace
}  // namespace dfgap
