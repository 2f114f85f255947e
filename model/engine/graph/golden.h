#pragma once
// For the graph's tests: the golden tensors dfgap.golden writes (NCHW float32, in a model-format
// file) against the graph's NHWC views.
#include <string>

#include "common/result.h"
#include "model/engine/model_file.h"
#include "model/engine/tensor.h"

namespace dfgap::engine::graph::testing {

// The golden file the ctest fixture GraphGolden writes into the build tree.
std::string golden_path();
std::string weights_path();  // the shipped model, model/weights/dfgap-edge.dfgap, or the candidate

struct Parity {
  double max_abs_diff = 0;  // max |got - want|
  double max_abs_want = 0;  // max |want|
  double relative() const { return max_abs_want > 0 ? max_abs_diff / max_abs_want : max_abs_diff; }
};

// Copies the golden NCHW tensor `name` (batch 1) into the NHWC view `into`; shapes must agree.
Status load_nhwc(const ModelFile& golden, const std::string& name, const Tensor& into);
// Compares `got` element by element with the golden tensor `name` of the same element count
// (vectors and matrices, where the layouts agree).
Result<Parity> compare_flat(const ModelFile& golden, const std::string& name, const Tensor& got);
// Compares the NHWC view `got` with the golden NCHW tensor `name`.
Result<Parity> compare_nhwc(const ModelFile& golden, const std::string& name, const Tensor& got);

}  // namespace dfgap::engine::graph::testing
