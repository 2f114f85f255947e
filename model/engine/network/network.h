#pragma once
// The DFGAP network as the engine runs it, built in one place for the application, the
// quantizer, the benchmark and the tests: the segmentation graph (image to detections and their
// part masks) and the pose graph (part crops to poses), over weights the caller owns.
#include <optional>
#include <vector>

#include "common/result.h"
#include "model/engine/graph/box_head.h"
#include "model/engine/graph/graph.h"
#include "model/engine/graph/layers.h"
#include "model/engine/graph/part_crops.h"
#include "model/engine/graph/part_masks.h"
#include "model/engine/graph/pose.h"
#include "model/engine/graph/rpn.h"
#include "model/engine/graph/segmentation.h"
#include "model/engine/model_file.h"
#include "model/engine/ops/xnnpack/thread_pool.h"
#include "model/engine/weight_block.h"

namespace dfgap::engine::network {

// The file's weights, its convolutions stored OHWI for the stages asked for (both graphs may
// read one block). Refuses a file without a stage asked for.
Result<WeightBlock> load_weights(ModelFile file, bool segmentation, bool pose);

struct SegmentationOptions {
  const ops::xnn::ThreadPool* xnnpack = nullptr;  // null: every step on the reference kernels
  std::optional<float> score_threshold;           // replaces the file's seg.score_threshold
  // Paste the detections' masks at this size (the pose stage's input); none: stop at the
  // 28x28 mask probabilities.
  std::optional<graph::PartMaskOptions> part_masks;
  std::vector<graph::QuantizableLayer>* quantizable = nullptr;  // the quantizer's record
  // Keep every stage's output alive to the end of the graph, for the tests and the calibration
  // that read them (a larger arena); otherwise only the detections and part masks.
  bool keep_intermediates = false;
};

struct SegmentationGraph {
  graph::Graph graph;
  int image_size = 0;  // the square network input, features.image [1, S, S, 3]
  graph::SegmentationFeatures features;
  graph::RpnOutputs rpn;
  graph::Detections detections;
  graph::TensorId mask_probs = -1;  // [detections_per_image, 28, 28]
  std::optional<graph::PartMasks> parts;
};

// `weights` (load_weights with segmentation) must outlive the graph.
Result<SegmentationGraph> build_segmentation(const WeightBlock& weights, const SegmentationOptions& options);

struct PoseOptions {
  const ops::xnn::ThreadPool* xnnpack = nullptr;
  int max_parts = 16;  // the batch the graph is planned for
  // The graph crops the parts from a camera image and its part masks (the application, the
  // calibration); none: its inputs are the crops themselves (the tests, the benchmark).
  std::optional<graph::CameraIntrinsics> camera;
  std::vector<graph::QuantizableLayer>* quantizable = nullptr;
  bool keep_intermediates = false;  // as SegmentationOptions
};

struct PoseGraph {
  graph::Graph graph;
  std::optional<graph::PartCropInputs> frame;  // with a camera: image, masks, classes, count
  std::optional<graph::PartCrops> crops;       // with a camera: what the crop step made
  graph::PoseInputs inputs;                    // what the pose stage reads
  graph::PoseOutputs outputs;
};

// `weights` (load_weights with pose) must outlive the graph.
Result<PoseGraph> build_pose(const WeightBlock& weights, const PoseOptions& options);

}  // namespace dfgap::engine::network
