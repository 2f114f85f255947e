#include "model/engine/detect/box_coder.h"

#include <algorithm>
#include <cmath>

namespace dfgap::engine::detect {

namespace {
// det_utils.BoxCoder's bbox_xform_clip default, a Python float narrowed to float32 by clamp.
const float kXformClip = static_cast<float>(std::log(1000.0 / 16.0));
}  // namespace

// The expression order of decode_single, so float32 rounding matches step for step.
Box decode_box(const Box& ref, const float* delta, const BoxCoderWeights& w) {
  const float width = ref.x2 - ref.x1;
  const float height = ref.y2 - ref.y1;
  const float ctr_x = ref.x1 + 0.5f * width;
  const float ctr_y = ref.y1 + 0.5f * height;
  const float dx = delta[0] / w.wx;
  const float dy = delta[1] / w.wy;
  const float dw = std::min(delta[2] / w.ww, kXformClip);
  const float dh = std::min(delta[3] / w.wh, kXformClip);
  const float pred_ctr_x = dx * width + ctr_x;
  const float pred_ctr_y = dy * height + ctr_y;
  const float half_w = 0.5f * (std::exp(dw) * width);
  const float half_h = 0.5f * (std::exp(dh) * height);
  return Box{pred_ctr_x - half_w, pred_ctr_y - half_h, pred_ctr_x + half_w, pred_ctr_y + half_h};
}

Box clip_box(const Box& b, float height, float width) {
  return Box{std::clamp(b.x1, 0.0f, width), std::clamp(b.y1, 0.0f, height),
             std::clamp(b.x2, 0.0f, width), std::clamp(b.y2, 0.0f, height)};
}

}  // namespace dfgap::engine::detect
