#include "quantize/float_network.h"

#include "model/engine/graph/box_head.h"
#include "model/engine/graph/mask_head.h"
#include "model/engine/graph/rpn.h"
#include "model/engine/graph/segmentation.h"
#include "model/engine/ops/xnnpack/operator.h"

namespace dfgap::quantize {

Result<FloatNetwork> build_float_network(const std::string& model_path, const engine::ops::xnn::ThreadPool* pool,
                                         bool accept_int8, const engine::graph::PartMaskOptions* part_masks) {
  using namespace engine::graph;
  Result<engine::ModelFile> file = engine::ModelFile::open(model_path);
  if (!file) return file.error();
  if (!accept_int8 && (file->header().flags & engine::kFlagQuantized))
    return Error{model_path + ": already quantized (the quantizer takes a float model)"};
  if (!file->config().contains("seg")) return Error{model_path + ": no segmentation stage"};
  const nlohmann::json seg = file->config()["seg"];
  std::vector<std::string_view> modules(std::begin(kSegmentationConvModules), std::end(kSegmentationConvModules));
  modules.insert(modules.end(), std::begin(kDetectionConvModules), std::end(kDetectionConvModules));
  const std::vector<std::string> convs = conv_weight_names(*file, modules);
  Result<engine::WeightBlock> w = engine::WeightBlock::load(std::move(*file), convs);
  if (!w) return w.error();
  FloatNetwork net;
  net.weights = std::make_unique<engine::WeightBlock>(std::move(*w));
  GraphBuilder b;
  Layers l{b, *net.weights, pool, &net.layers};
  Result<SegmentationFeatures> f = add_segmentation_features(l, seg);
  if (!f) return f.error();
  const TensorId levels[] = {f->p2, f->p3, f->p4, f->p5};
  Result<RpnOutputs> rpn = add_rpn(l, seg, levels);
  if (!rpn) return rpn.error();
  // The RoI heads read P2..P4 (seg_net.py's box and mask pooling).
  const TensorId pooled[] = {f->p2, f->p3, f->p4};
  Result<Detections> det = add_box_head(l, seg, pooled, *rpn, std::nullopt);
  if (!det) return det.error();
  Result<TensorId> masks = add_mask_head(l, seg, pooled, *det);
  if (!masks) return masks.error();
  for (TensorId id : {rpn->boxes, rpn->scores, rpn->count, f->p2, f->p3, f->p4, f->p5, det->boxes, det->scores,
                      det->labels, det->count, *masks})
    b.output(id);
  if (part_masks != nullptr) {
    Result<PartMasks> parts = add_part_masks(l, static_cast<int>(b.shape(f->image)[1]), *det, *masks, *part_masks);
    if (!parts) return parts.error();
    for (TensorId id : {parts->masks, parts->detection, parts->count}) b.output(id);
    net.part_masks = *parts;
  }
  if (f->has_mixture)
    for (TensorId id : {f->mixture.mu, f->mixture.sigma, f->mixture.rho, f->mixture.map}) b.output(id);
  Result<Graph> g = b.build(engine::ops::xnn::kReadPadBytes, net.weights->owned_bytes());
  if (!g) return g.error();
  net.graph = std::move(*g);
  net.image = f->image;
  net.features = *f;
  net.rpn = *rpn;
  net.detections = *det;
  net.mask_probs = *masks;
  net.image_size = static_cast<int>(b.shape(f->image)[1]);
  return net;
}

}  // namespace dfgap::quantize
