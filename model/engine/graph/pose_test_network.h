#pragma once
// For the pose stage's tests: the shipped model's pose stage built as a graph for max_parts
// crops, with the weights it reads (which must outlive it), and the golden pose inputs written
// into it.
#include <string>

#include "common/result.h"
#include "model/engine/graph/pose.h"
#include "model/engine/model_file.h"
#include "model/engine/weight_block.h"

namespace dfgap::engine::graph::testing {

struct PoseNetwork {
  WeightBlock weights;
  Graph graph;
  nlohmann::json config;  // the model's "pose" section
  PoseInputs inputs;
  PoseOutputs outputs;
};

// Every output kept alive to the end of the graph; xnnpack: the ViT's patch embedding and every
// linear of the stage on XNNPACK on that pool (null: all on the reference kernels). model: the
// model file (empty: the shipped float model; the benchmark passes its paper-size one, the
// quantizer's tests an int8 one).
Result<PoseNetwork> build_pose(int max_parts, const ops::xnn::ThreadPool* xnnpack = nullptr,
                               const std::string& model = {});

// Copies the golden view-0 pose inputs (pose.view0.crop NCHW, geometry, cls) into the graph's
// input views and sets the count; returns the number of parts.
Result<int> load_pose_inputs(const ModelFile& golden, const PoseNetwork& net);

// The golden (P, C, H, W) tensor `name` into rows 0..P-1 of the NHWC view `into` [P_max, H, W, C].
Status load_parts_nhwc(const ModelFile& golden, const std::string& name, const Tensor& into);

}  // namespace dfgap::engine::graph::testing
