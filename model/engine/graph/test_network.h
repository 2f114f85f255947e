#pragma once
// For the graph's tests: the shipped model's segmentation features built as a graph, with the
// weights it reads (which must outlive it), and the RPN on its pyramid.
#include <string>

#include "common/result.h"
#include "model/engine/graph/rpn.h"
#include "model/engine/graph/segmentation.h"

namespace dfgap::engine::graph::testing {

struct SegmentationNetwork {
  WeightBlock weights;
  Graph graph;
  SegmentationFeatures features;
  RpnOutputs rpn;
};

// model/weights/dfgap-edge.dfgap (or the model file at `model`: the benchmark's paper-size one);
// the outputs kept alive to the end of the graph. xnnpack: run the convolutions on XNNPACK on
// that pool (null: every step on the reference kernels).
Result<SegmentationNetwork> build_segmentation(const ops::xnn::ThreadPool* xnnpack = nullptr,
                                               const std::string& model = {});

}  // namespace dfgap::engine::graph::testing
