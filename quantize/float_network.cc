#include "quantize/float_network.h"

#include "model/engine/network/network.h"

namespace dfgap::quantize {

Result<FloatNetwork> build_float_network(const std::string& model_path, const engine::ops::xnn::ThreadPool* pool,
                                         bool accept_int8, const engine::graph::PartMaskOptions* part_masks) {
  Result<engine::ModelFile> file = engine::ModelFile::open(model_path);
  if (!file) return file.error();
  if (!accept_int8 && (file->header().flags & engine::kFlagQuantized))
    return Error{model_path + ": already quantized (the quantizer takes a float model)"};
  Result<engine::WeightBlock> w = engine::network::load_weights(std::move(*file), true, false);
  if (!w) return with_context(model_path, w.error());
  FloatNetwork net;
  net.weights = std::make_unique<engine::WeightBlock>(std::move(*w));
  engine::network::SegmentationOptions o;
  o.xnnpack = pool;
  o.quantizable = &net.layers;
  o.keep_intermediates = true;
  if (part_masks != nullptr) o.part_masks = *part_masks;
  Result<engine::network::SegmentationGraph> g = engine::network::build_segmentation(*net.weights, o);
  if (!g) return g.error();
  net.graph = std::move(g->graph);
  net.image = g->features.image;
  net.features = g->features;
  net.rpn = g->rpn;
  net.detections = g->detections;
  net.mask_probs = g->mask_probs;
  net.part_masks = g->parts;
  net.image_size = g->image_size;
  return net;
}

}  // namespace dfgap::quantize
