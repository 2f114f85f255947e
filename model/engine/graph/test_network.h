#pragma once
// For the graph's tests: the shipped model's segmentation features built as a graph, with the
// weights it reads (which must outlive it), the RPN on its pyramid and the RoI heads after it.
#include <optional>

#include "common/result.h"
#include "model/engine/graph/box_head.h"
#include "model/engine/graph/part_masks.h"
#include "model/engine/graph/rpn.h"
#include "model/engine/graph/segmentation.h"

namespace dfgap::engine::graph::testing {

struct SegmentationNetwork {
  WeightBlock weights;
  Graph graph;
  SegmentationFeatures features;
  RpnOutputs rpn;
  Detections detections;
  TensorId mask_probs;  // [detections_per_image, 28, 28]
  PartMasks parts;
};

// What the golden file was made with (golden_head_options) or the model's config.
struct HeadOptions {
  std::optional<float> score_threshold;  // replaces seg.score_threshold
  PartMaskOptions parts;
};

// The options the golden file's heads ran with: meta.golden.options.score_threshold and view 0's
// size, where the pose stage's masks are pasted.
Result<HeadOptions> golden_head_options(const ModelFile& golden);

// model/weights/dfgap-edge.dfgap; the outputs kept alive to the end of the graph. xnnpack: run
// the convolutions on XNNPACK on that pool (null: every step on the reference kernels).
Result<SegmentationNetwork> build_segmentation(const ops::xnn::ThreadPool* xnnpack = nullptr,
                                               const HeadOptions& heads = {});

}  // namespace dfgap::engine::graph::testing
