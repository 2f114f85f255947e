#pragma once
// The float network the quantizer calibrates, built from the float model file with every
// convolution and linear layer recorded (Layers::quantizable): the segmentation stage from the
// image to the RoI heads' detections and mask probabilities.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/result.h"
#include "model/engine/graph/graph.h"
#include "model/engine/graph/box_head.h"
#include "model/engine/graph/layers.h"
#include "model/engine/graph/part_masks.h"
#include "model/engine/graph/rpn.h"
#include "model/engine/graph/segmentation.h"
#include "model/engine/ops/xnnpack/thread_pool.h"
#include "model/engine/weight_block.h"

namespace dfgap::quantize {

struct FloatNetwork {
  std::unique_ptr<engine::WeightBlock> weights;  // read by the graph's steps: outlives it
  engine::graph::Graph graph;
  engine::graph::TensorId image = -1;
  int image_size = 0;
  engine::graph::SegmentationFeatures features;  // kept alive to the end of the graph
  engine::graph::RpnOutputs rpn;
  engine::graph::Detections detections;
  engine::graph::TensorId mask_probs = -1;
  // The detections' masks pasted at the camera's size, when asked for: the parts the pose
  // stage's calibration crops from a recording or images (no ground truth there).
  std::optional<engine::graph::PartMasks> part_masks;
  std::vector<engine::graph::QuantizableLayer> layers;
};

// pool: the float graph's convolutions on XNNPACK (null: the reference kernels). A quantized
// file is refused unless accept_int8 (the tests compare the int8 graph with the float one).
// part_masks: also paste the detections' part masks (graph/part_masks.h) with these options.
Result<FloatNetwork> build_float_network(const std::string& model_path, const engine::ops::xnn::ThreadPool* pool,
                                         bool accept_int8 = false,
                                         const engine::graph::PartMaskOptions* part_masks = nullptr);

}  // namespace dfgap::quantize
