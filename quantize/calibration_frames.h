#pragma once
// The calibration frames, each as the segmentation network's input: the image resized to S x S
// with OpenCV's area interpolation and scaled to [0, 1], RGB, NHWC floats — what the reference
// (model/train/dfgap/seg_data.py resize_view) feeds the network, so calibration sees the
// activations the network was trained on. From a dataset split (a directory with index.txt and
// rgb/<view>.png: the first views in index order), or anything the replay source reads (a
// recording, a segment file, a directory of PNG / JPEG images: the first frames in order).
#include <filesystem>
#include <functional>
#include <vector>

#include "common/result.h"

namespace dfgap::quantize {

using Progress = std::function<void(size_t done, size_t total)>;

// Error: nothing readable at path, a view or frame that cannot be decoded (named), or fewer
// than one frame.
Result<std::vector<std::vector<float>>> load_calibration_frames(const std::filesystem::path& path, int image_size,
                                                                size_t max_frames);

// A calibration frame at the camera's size, RGB 8-bit (width * 3 per row): what the pose
// stage crops its parts from.
struct RgbFrame {
  int width = 0, height = 0;
  std::vector<unsigned char> rgb;
};
// The same frames as load_calibration_frames, before the resize; same errors.
Result<std::vector<RgbFrame>> load_calibration_rgb(const std::filesystem::path& path, size_t max_frames);
// Whether path is a dataset split (index.txt): its views carry part masks and a camera.
bool is_dataset_split(const std::filesystem::path& path);

// One RGB image (8-bit, width * 3 per row) as the network input.
std::vector<float> network_input(const unsigned char* rgb, int width, int height, int image_size);

}  // namespace dfgap::quantize
