#pragma once
// The part crop I_k the pose network sees, crop.py's specification (mask_box, crop_part): the
// same OpenCV warp on the same inputs (computed bit for bit by affine_crop.h, which allocates
// nothing), so the crops agree with the reference exactly up to float32 rounding of the
// normalisation.
#include <cstdint>

#include "model/engine/detect/crop_geometry.h"

namespace dfgap::engine::detect {

// crop.MIN_SIDE: the smallest crop side in pixels of model files without pose.min_crop_side.
inline constexpr double kMinCropSide = 8.0;

// mask_box: the square crop around the nonzero pixels of an h x w mask; false when the mask is
// empty (crop.py raises).
bool mask_box(const uint8_t* mask, int h, int w, double crop_context, CropBox* box,
              double min_side = kMinCropSide);

// crop_part's steps 3-6: rgb (h, w, 3) uint8 and mask (h, w) uint8, 0 outside and 255 inside
// (paste_mask's kMaskInside), to the network input (size, size, 3) NHWC float32, ImageNet-
// normalised. scratch holds 4 * size * size bytes (the warped image and mask).
void crop_part(const uint8_t* rgb, const uint8_t* mask, int h, int w, const CropBox& box, int size,
               double outside_gain, uint8_t* scratch, float* out);

}  // namespace dfgap::engine::detect
