#pragma once
// Setup-time checks of tensor views shared by the kernels: each failure names the operator, the
// tensor and the shape it got, so a graph wired wrongly fails at init with a readable message.
#include <string>

#include "common/result.h"
#include "model/engine/tensor.h"

namespace dfgap::engine::ops {

std::string shape_string(const Shape& s);

// dtype and rank (rank < 0: any rank); `what` reads "conv2d input".
Status check_tensor(const Tensor& t, DType dtype, int rank, const char* what);

// t's shape must equal `want`.
Status check_shape(const Tensor& t, const Shape& want, const char* what);

}  // namespace dfgap::engine::ops
