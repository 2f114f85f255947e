#pragma once
// The RPN's anchors, as torchvision's AnchorGenerator lays them out, so that anchor i lines up
// with the i-th objectness logit and box delta of the RPN head read in NHWC order.
#include <span>

#include "model/engine/detect/box.h"

namespace dfgap::engine::detect {

// Cell anchors of one level, centred on 0: ratio-major, size-minor (ratios.size() * sizes.size()
// boxes). Writes into out, which must hold that many; returns the count written (0 if too small).
int cell_anchors(std::span<const float> sizes, std::span<const float> ratios, std::span<Box> out);

// The cell anchors shifted to every location of a grid_h x grid_w map of the given strides,
// locations row-major (y, then x), the cell anchors innermost. out holds
// grid_h * grid_w * cell.size() boxes; returns the count written (0 if out is too small).
int grid_anchors(std::span<const Box> cell, int grid_h, int grid_w, int stride_h, int stride_w,
                 std::span<Box> out);

}  // namespace dfgap::engine::detect
