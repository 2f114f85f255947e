#pragma once
// What the loop hands from thread to thread for one frame: its RGB image, the parts the model
// found with their masks and poses, and the per-stage times. Sized once for the camera's frame
// size and the configured part count (make_frame_result), then reused: the hand-offs pass
// pointers to preallocated ones and nothing on the frame path allocates.
#include <array>
#include <cstdint>
#include <vector>

#include "hal/plc/register_map.h"

namespace dfgap::edge {

struct PartResult {
  int part_class = 0;  // GAPart class 0-8
  float score = 0;
  bool has_pose = false;
  std::array<float, 9> rotation{};     // row-major, p_cam = R p_part + t
  std::array<float, 3> translation{};  // metres, camera frame
  float sigma_rotation_deg = 0;        // the model's predicted RMS errors
  float sigma_translation_m = 0;
};

// Nanoseconds per stage of one frame (docs/application.md, "Timing").
struct StageTimes {
  int64_t capture = 0;       // from the source handing the frame out to its RGB copy being ready
  int64_t preprocess = 0;    // resize to the network's input and scale to [0, 1]
  int64_t segmentation = 0;  // the segmentation graph, up to the part masks
  int64_t pose = 0;          // the crops and the pose graph
  int64_t publish = 0;       // grasp targets, the register snapshot and its hand-over
};

struct FrameResult {
  uint64_t sequence = 0;          // the source's frame sequence
  int64_t t_capture = 0;          // CLOCK_MONOTONIC ns when the source took the frame
  int64_t t_capture_unix_ms = 0;  // the same moment on the wall clock
  uint32_t trigger_id = 0;        // 0 when free-running
  int width = 0, height = 0;
  int count = 0;                  // parts[0, count) and masks [0, count) are set
  std::array<PartResult, plc::kMaxPartsCap> parts{};
  std::vector<uint8_t> masks;     // [max_parts, height, width], 0 / 255
  std::vector<uint8_t> rgb;       // [height, width, 3]
  StageTimes times;
  const uint8_t* mask(int i) const { return masks.data() + size_t(i) * size_t(width) * size_t(height); }
};

inline FrameResult make_frame_result(int width, int height, int max_parts) {
  FrameResult r;
  r.width = width;
  r.height = height;
  r.masks.assign(size_t(max_parts) * size_t(width) * size_t(height), 0);
  r.rgb.assign(size_t(width) * size_t(height) * 3, 0);
  return r;
}

}  // namespace dfgap::edge
