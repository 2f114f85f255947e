#pragma once
// PyTorch stores a Conv2d weight as OIHW (out, in / groups, kernel h, kernel w); the engine's
// kernels read OHWI (tensor.h's layout rule), so the input channels of one output channel and
// one kernel tap are contiguous, as NHWC activations are. Converted once, at load.
#include <cstddef>

#include "model/engine/tensor.h"

namespace dfgap::engine {

Shape ohwi_shape(const Shape& oihw);
// Where a dimension of OIHW lands in OHWI (a per-channel quantization axis moves with it).
int ohwi_axis(int oihw_axis);
// dst[o][h][w][i] = src[o][i][h][w] for elements of element_size bytes; src and dst do not
// overlap and hold oihw.elements() elements.
void oihw_to_ohwi(const void* src, void* dst, const Shape& oihw, size_t element_size);

}  // namespace dfgap::engine
