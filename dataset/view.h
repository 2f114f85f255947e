#pragma once
// One rendered view in GAPartNet's layout and field meanings:
//   <split>/rgb/<name>.png          8-bit RGB
//   <split>/depth/<name>.npz        depth_map float32 HxW, metres, 0 = no geometry
//   <split>/segmentation/<name>.npz semantic_segmentation, instance_segmentation int32 HxW
//   <split>/bbox/<name>.json        bbox_pose_dict (GAPartNet's .pkl content as JSON)
//   <split>/metafile/<name>.json    camera, category, joint states
// Names are "{category}_{model_id}_{camera_idx}_{render_idx}". docs/dataset.md has every field.
#include <array>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>
#include <opencv2/core.hpp>

#include "common/result.h"
#include "dataset/gapart.h"

namespace dfgap {

// OpenCV pinhole camera (x right, y down, z forward; pixel centres at integer coordinates).
struct CameraModel {
  int width = 0;
  int height = 0;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  // GAPartNet's metafile names these world2camera_rotation and camera2world_translation; the
  // rotation in fact takes camera axes to world axes: p_world = R * p_cam + t.
  Eigen::Matrix3d cam_to_world = Eigen::Matrix3d::Identity();
  Eigen::Vector3d position = Eigen::Vector3d::Zero();

  Eigen::Vector3d world_to_camera(const Eigen::Vector3d& p_world) const;
  Eigen::Vector2d project(const Eigen::Vector3d& p_cam) const;
};

// A rigid part pose in the camera frame: p_cam = R * p_part + t, R's columns the part's axes.
struct PartPose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

struct PartAnnotation {
  std::string link_name;
  int instance_id = 0;  // the value of its pixels in instance_segmentation
  PartClass cls = PartClass::kLineFixedHandle;
  // World pose and size of the canonical box: p_world = R_world * p_part + T_world, the box spans
  // [-S/2, S/2]. (GAPartNet's pickled R is this matrix's transpose; the files follow GAPartNet.)
  Eigen::Matrix3d R_world = Eigen::Matrix3d::Identity();
  Eigen::Vector3d T_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d S = Eigen::Vector3d::Zero();
  std::array<Eigen::Vector3d, 8> bbox_world{};  // GAPartNet's vertex order
  int pixels = 0;                               // visible pixels in this view

  PartPose pose_in(const CameraModel& cam) const;
};

struct ViewMeta {
  std::string name;
  std::string category;
  int model_id = 0;
  int camera_idx = 0;
  int render_idx = 0;
  CameraModel camera;
  std::vector<std::pair<std::string, double>> joint_qpos;  // radians or metres, joint order
  // Rendered size over life size (1: metric); real GAPartNet renders lack it and read as 1.
  double object_scale = 1.0;
};

struct View {
  ViewMeta meta;
  cv::Mat rgb;       // CV_8UC3, RGB order
  cv::Mat depth;     // CV_32F metres
  cv::Mat semantic;  // CV_32S class index, kPixelBackground, kPixelObjectBody
  cv::Mat instance;  // CV_32S instance id, kPixelBackground, kPixelObjectBody
  std::vector<PartAnnotation> parts;
};

// The canonical box corners in GAPartNet's order: (-x,+y,+z), (+x,+y,+z), (+x,-y,+z), (-x,-y,+z),
// then the same with -z, scaled by S/2.
std::array<Eigen::Vector3d, 8> canonical_corners(const Eigen::Vector3d& S);

std::string view_name(const std::string& category, int model_id, int camera_idx, int render_idx);

// Which parts of a view to read; the evaluator needs no RGB or depth.
struct ViewFields {
  bool rgb = true;
  bool depth = true;
  bool segmentation = true;
};

// The view names of a split: index.txt when present (ours), else every rgb/*.png (real renders).
Result<std::vector<std::string>> list_views(const std::filesystem::path& split_dir);
Result<ViewMeta> read_meta(const std::filesystem::path& split_dir, const std::string& name);
Result<std::vector<PartAnnotation>> read_parts(const std::filesystem::path& split_dir,
                                               const std::string& name);
Result<View> read_view(const std::filesystem::path& split_dir, const std::string& name,
                       ViewFields fields = {});
// Writes all five files; each goes to a temporary name first and is renamed into place, so a
// killed writer leaves no half file under the final name.
Status write_view(const std::filesystem::path& split_dir, const View& view);

}  // namespace dfgap
