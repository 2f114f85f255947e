#pragma once
// The float pose stage the quantizer calibrates, built from the float model file with every
// linear and the ViT's patch embedding recorded (Layers::quantizable, live rows = the crop
// count): the crop step (graph/part_crops.h) on a camera image and its part masks, then the pose
// stage (graph/pose.h) on those crops, so calibration sees the crops the application poses.
#include <memory>
#include <string>
#include <vector>

#include "common/result.h"
#include "model/engine/graph/graph.h"
#include "model/engine/graph/layers.h"
#include "model/engine/graph/part_crops.h"
#include "model/engine/graph/pose.h"
#include "model/engine/ops/xnnpack/thread_pool.h"
#include "model/engine/weight_block.h"

namespace dfgap::quantize {

struct PoseNetwork {
  std::unique_ptr<engine::WeightBlock> weights;  // read by the graph's steps: outlives it
  engine::graph::Graph graph;
  engine::graph::PartCropInputs inputs;  // image [H, W, 3] u8, masks [P, H, W] u8, classes, count
  engine::graph::PartCrops crops;
  engine::graph::PoseOutputs pose;
  int max_parts = 0;
  std::vector<engine::graph::QuantizableLayer> layers;
};

// camera: the frames' (fixed for the graph); max_parts: the pose batch. pool: the pose stage's
// layers on XNNPACK (null: the reference kernels). A quantized file is refused unless
// accept_int8 (the tests compare the int8 stage with the float one).
Result<PoseNetwork> build_pose_network(const std::string& model_path, const engine::ops::xnn::ThreadPool* pool,
                                       const engine::graph::CameraIntrinsics& camera, int max_parts,
                                       bool accept_int8 = false);

}  // namespace dfgap::quantize
