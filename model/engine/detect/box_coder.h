#pragma once
// Box regression decoding and the box filters the RPN and the box head apply: torchvision's
// BoxCoder.decode_single, clip_boxes_to_image and remove_small_boxes, in float32 as there.
#include "model/engine/detect/box.h"

namespace dfgap::engine::detect {

struct BoxCoderWeights {
  float wx, wy, ww, wh;
};

// RegionProposalNetwork builds BoxCoder((1, 1, 1, 1)); RoIHeads with bbox_reg_weights=None
// (seg_net.py) uses (10, 10, 5, 5).
inline constexpr BoxCoderWeights kRpnBoxWeights{1.0f, 1.0f, 1.0f, 1.0f};
inline constexpr BoxCoderWeights kHeadBoxWeights{10.0f, 10.0f, 5.0f, 5.0f};

// delta = (dx, dy, dw, dh) relative to ref; dw and dh are capped at log(1000 / 16) before exp.
Box decode_box(const Box& ref, const float* delta, const BoxCoderWeights& w);

// x into [0, width], y into [0, height].
Box clip_box(const Box& b, float height, float width);

// remove_small_boxes' keep test: both sides at least min_size.
inline bool box_big_enough(const Box& b, float min_size) {
  return b.x2 - b.x1 >= min_size && b.y2 - b.y1 >= min_size;
}

}  // namespace dfgap::engine::detect
