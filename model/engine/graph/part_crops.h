#pragma once
// The part crops I_k the pose stage sees, as a graph step (crop.py via detect/part_crop.h): for
// each live part mask, its square box (mask_box), the crop warped from the camera image, dimmed
// outside the mask and ImageNet-normalised (crop_part), and the box's geometry on the camera
// plane (crop_geometry). Parts whose mask is empty get no crop: the crops are packed, in mask
// order, as golden.py's _part_masks skips empty masks, and `source` says which mask each came from.
#include <nlohmann/json.hpp>

#include "common/result.h"
#include "model/engine/graph/graph.h"

namespace dfgap::engine::graph {

// The camera the frames come from: its image size and pinhole intrinsics (pixel centres at
// integer coordinates, crop.py's convention), fixed for a built graph.
struct CameraIntrinsics {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

struct PartCropInputs {
  TensorId image;    // [H, W, 3] uint8 RGB
  TensorId masks;    // [P, H, W] uint8, 0 outside, 255 inside (detect/paste_mask's kMaskInside)
  TensorId classes;  // [P] int32 part class per mask
  TensorId count;    // [1] int32 live masks, 0..P
};

struct PartCrops {
  TensorId crops;     // [P, C, C, 3] float NHWC: PoseInputs::crops
  TensorId geometry;  // [P, 4] float: PoseInputs::geometry
  TensorId boxes;     // [P, 3] float (u, v, side) in image pixels, for mapping keypoints back
  TensorId classes;   // [P] int32: PoseInputs::classes
  TensorId source;    // [P] int32: the mask index of each crop
  TensorId count;     // [1] int32 crops made (masks that were not empty): PoseInputs::count
};

// pose: the config's "pose" object (crop_size, crop_context, outside_mask_gain, optional min_crop_side). The step
// refuses a count outside 0..P (the only frame input it cannot make sense of).
Result<PartCrops> add_part_crops(GraphBuilder& b, const nlohmann::json& pose, const CameraIntrinsics& camera,
                                 const PartCropInputs& in);

}  // namespace dfgap::engine::graph
