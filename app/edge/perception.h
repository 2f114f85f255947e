#pragma once
// The model as the loop runs it: the segmentation graph (image -> part masks at the view's size)
// and, where the model has a pose stage and the camera is calibrated, the pose graph (part crops
// -> R, t and their predicted errors), both built once from the model file with one weight block
// and one XNNPACK pool. run() takes a packed RGB frame of the configured size and fills a
// FrameResult; after the first call it allocates nothing.
//
// Preprocessing is predict.py's: cv::resize with INTER_AREA to the network's input (bit-exact,
// allocation-free: area_resize.h), then / 255.
#include <filesystem>
#include <memory>
#include <optional>
#include <span>

#include "app/edge/frame_result.h"
#include "common/result.h"

namespace dfgap::edge {

struct PerceptionOptions {
  std::filesystem::path model;
  int threads = 1;                        // XNNPACK pool; 0: reference kernels only
  std::optional<double> score_threshold;  // replaces seg.score_threshold
  int max_parts = 16;
  int width = 0, height = 0;              // the frames' size (the masks are pasted at it)
  std::optional<std::array<double, 4>> intrinsics;  // fx fy cx cy; none: no pose stage
};

class Perception {
 public:
  static Result<std::unique_ptr<Perception>> create(const PerceptionOptions& options);
  ~Perception();
  Perception(const Perception&) = delete;
  Perception& operator=(const Perception&) = delete;

  // rgb: height * width * 3 bytes. Sets out.count, parts, masks and the preprocess,
  // segmentation and pose times. Error only from the graph's per-frame checks.
  Status run(std::span<const uint8_t> rgb, FrameResult& out);

  bool has_pose() const;
  int input_size() const;    // the segmentation network's square input
  std::string describe() const;  // model, stages, arena sizes, kernels: for the start-up log

 private:
  struct Impl;
  explicit Perception(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace dfgap::edge
