#pragma once
// The detections' masks pasted into the view the pose stage crops from (golden.py's
// _part_masks, as predict.segment): each detection's 28 x 28 probabilities pasted into its box
// scaled to the view (seg_net.paste_masks: paste_masks_in_image, then > 0.5), in detection
// order, keeping the first max_parts non-empty masks. Masks are 0 / 255 (detect/paste_mask.h),
// what detect/part_crop.h's crop_part takes.
#include "common/result.h"
#include "model/engine/graph/box_head.h"

namespace dfgap::engine::graph {

inline constexpr float kMaskThreshold = 0.5f;  // seg_net.paste_masks' threshold (torchvision's)

struct PartMaskOptions {
  int max_parts = 16;  // the pose stage's batch; parts past it are not pasted
  int view_height = 0, view_width = 0;  // the view's size; 0: the network's
};

struct PartMasks {
  TensorId masks;      // [max_parts, view_height, view_width] u8, 0 / 255
  TensorId detection;  // [max_parts] int32: the detection row each mask is of
  TensorId count;      // [1] int32: how many masks this frame
};

// mask_probs: add_mask_head's [detections, M, M]; image_size: the network's.
Result<PartMasks> add_part_masks(Layers& l, int image_size, const Detections& det, TensorId mask_probs,
                                 const PartMaskOptions& o);

}  // namespace dfgap::engine::graph
