#pragma once
// A detection's M x M mask probabilities pasted into an image-size binary mask: torchvision's
// paste_masks_in_image (padding 1) followed by seg_net.paste_masks' threshold.
#include <cstdint>

#include "model/engine/detect/box.h"

namespace dfgap::engine::detect {

// The value paste_mask writes inside the part: 255, OpenCV's mask convention, so part_crop
// warps the mask as crop.py does (np.where(mask, 255, 0)).
inline constexpr uint8_t kMaskInside = 255;

// seg_net.paste_masks' scaling of a box from the network's square input to a view of
// height x width (each factor a Python float narrowed to float32 by the tensor product).
Box box_to_view(const Box& box, int net_size, int height, int width);

// mask (m x m, row-major, probabilities) into out (height x width, row-major): kMaskInside
// where the bilinearly resized, padded mask is > threshold inside the box's pixel range, 0
// elsewhere. Every pixel of out is written; returns whether any is inside. A box wholly outside
// the image gives an empty mask (torchvision raises there; detections are clipped to the image
// first). Allocates nothing: the resize is evaluated per output pixel.
bool paste_mask(const float* mask, int m, const Box& box, int height, int width, float threshold,
                uint8_t* out);

}  // namespace dfgap::engine::detect
