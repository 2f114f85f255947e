#pragma once
// The pose stage's calibration frames: each calibration frame's camera image with the masks
// and classes of its parts, which the pose network's crop step (quantize/pose_network.h) crops.
// From a dataset split the parts are the ground truth (as model/train/dfgap/golden.py falls back
// to when the model detects nothing), so calibration does not depend on what the float
// segmentation finds; from a recording or images, whose frames have no annotation, they are the
// segmentation's own part masks (graph/part_masks.h), as the application poses them.
#include <cstdint>
#include <filesystem>
#include <array>
#include <vector>

#include "common/result.h"
#include "model/engine/graph/part_crops.h"
#include "quantize/calibration_frames.h"
#include "quantize/float_network.h"
#include "quantize/pose_network.h"

namespace dfgap::quantize {

struct PartFrame {
  std::vector<uint8_t> image;    // [H, W, 3] RGB
  std::vector<uint8_t> masks;    // [parts, H, W] 0 / 255, the non-empty masks only
  std::vector<int32_t> classes;  // [parts] part class 0..8
  // [parts][3] ground-truth part translations in the camera frame (ground_truth_part_frames
  // only; empty for segmented frames), to judge a pose against the truth, not only against float
  std::vector<std::array<double, 3>> t_camera;
  int parts() const { return static_cast<int>(classes.size()); }
};

struct PartFrames {
  engine::graph::CameraIntrinsics camera;
  std::vector<PartFrame> frames;
};

// The split's first max_frames views (index order) with their first max_parts non-empty
// ground-truth part masks. Error: a view that cannot be read, or views of different cameras
// (the crop step is built for one).
Result<PartFrames> ground_truth_part_frames(const std::filesystem::path& split, int max_parts, size_t max_frames);

// The frame's parts as the float segmentation finds them: seg (built with part masks at the
// frame's size) is run on the frame, and its pasted masks and detection classes are kept.
Result<PartFrame> segmented_part_frame(const FloatNetwork& seg, const RgbFrame& frame);

// Writes the frame into the pose network's inputs (parts past its batch are dropped).
Status feed_part_frame(const PoseNetwork& net, const PartFrame& frame);

}  // namespace dfgap::quantize
