#pragma once
// An axis-aligned box in pixels, (x1, y1) the top-left and (x2, y2) the bottom-right corner:
// torchvision's (x1, y1, x2, y2) row, so arrays of Box are its (N, 4) tensors byte for byte.
namespace dfgap::engine::detect {

struct Box {
  float x1 = 0, y1 = 0, x2 = 0, y2 = 0;
};

// torchvision.ops.box_area: (x2 - x1) * (y2 - y1), negative for inverted boxes as there.
inline float box_area(const Box& b) { return (b.x2 - b.x1) * (b.y2 - b.y1); }

}  // namespace dfgap::engine::detect
