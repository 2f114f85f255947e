#pragma once
// The status page's picture of a frame: its part masks, part axes and a label per part (its row
// number in the page's table, class, score and the predicted rotation error) drawn over the
// camera image (eval/overlay.h), as a JPEG. A small frame is scaled up by a whole factor first,
// so that the labels stay legible. Runs on the page's renderer thread.
#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "app/edge/frame_result.h"
#include "app/edge/jpeg_encoder.h"
#include "common/result.h"

namespace dfgap::edge {

class FrameRenderer {
 public:
  // intrinsics (fx fy cx cy): where the part axes are drawn; none: masks and labels only.
  static Result<FrameRenderer> create(std::optional<std::array<double, 4>> intrinsics, int min_width = 640);

  Status render(const FrameResult& r, std::vector<uint8_t>& jpeg);
  int scale_for(int width) const;

 private:
  FrameRenderer(JpegEncoder encoder, std::optional<std::array<double, 4>> intrinsics, int min_width)
      : encoder_(std::move(encoder)), intrinsics_(intrinsics), min_width_(min_width) {}
  JpegEncoder encoder_;
  std::optional<std::array<double, 4>> intrinsics_;
  int min_width_;
};

}  // namespace dfgap::edge
