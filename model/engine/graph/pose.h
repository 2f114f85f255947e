#pragma once
// The pose stage of section 4.2 (model/train/dfgap/pose_net.py) on a batch of part crops planned
// for max_parts, of which a count tensor says how many are live this frame: the ViT/14 (vit.h),
// the global feature (CLS ++ an MLP of the crop geometry plus the class embedding), the keypoint
// head, the depth head on patch features sampled at the keypoints, the back-projection through
// the crop geometry, the RBF + spherical-harmonic encoding (eqs 15-20), the x / y / translation
// branches, Gram-Schmidt and the log-variance head. Step names start with "pose.".
#include <string_view>

#include <nlohmann/json.hpp>

#include "common/result.h"
#include "model/engine/graph/vit.h"

namespace dfgap::engine::graph {

// The only rank-4 weight of the stage, for conv_weight_names (stored OHWI).
inline constexpr std::string_view kPoseConvModules[] = {"pose.vit.patch_embed"};

struct PoseInputs {
  TensorId crops;     // [P, C, C, 3] float NHWC, normalised as crop.py (part_crops.h writes them)
  TensorId geometry;  // [P, 4] float: crop.CropBox.geometry
  TensorId classes;   // [P] int32 part class 0..8
  TensorId count;     // [1] int32 live parts, 0..P
};

struct PoseOutputs {
  VitOutputs vit;
  TensorId keypoints;    // [P, N, 2] crop coordinates in [0, 1]^2
  TensorId depths;       // [P, N] keypoint depths z_i, metres
  TensorId points;       // [P, N, 3] 3D keypoints in the camera frame, metres
  TensorId encoding;     // [P, N * E] keypoint encodings, keypoint-major (the flattened (N, E))
  TensorId rotation;     // [P, 3, 3] row-major, columns the part's x, y, z axes
  TensorId translation;  // [P, 3] metres
  TensorId log_var_rot;  // [P] log-variance of the rotation error, radians^2
  TensorId log_var_t;    // [P] log-variance of the translation error, metres^2
};

// pose: the config's "pose" object (with optional side_classes: the side head of pose_net.py turns
// those classes' rotation 180 deg about z); only the paper's full model (keypoints, depth, encoding
// "sh", class_input) is supported. Weights "pose.*". The first step refuses a count outside
// [0, P] or a live part's class outside the class embedding; later steps cannot fail.
Result<PoseOutputs> add_pose(Layers& l, const nlohmann::json& pose, int max_parts, const PoseInputs& in);

}  // namespace dfgap::engine::graph
