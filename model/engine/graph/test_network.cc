#include "model/engine/graph/test_network.h"

#include "model/engine/graph/golden.h"
#include "model/engine/graph/mask_head.h"
#include "model/engine/ops/xnnpack/operator.h"

namespace dfgap::engine::graph::testing {

Result<HeadOptions> golden_head_options(const ModelFile& golden) {
  const nlohmann::json& g = golden.meta().contains("golden") ? golden.meta()["golden"] : nlohmann::json();
  if (!g.contains("views") || !g["views"].is_array() || g["views"].empty())
    return Error{"golden file: no meta.golden.views"};
  const nlohmann::json& v = g["views"][0];
  if (!v.contains("height") || !v["height"].is_number_integer() || !v.contains("width") || !v["width"].is_number_integer())
    return Error{"golden file: view 0 has no height / width"};
  HeadOptions o;
  o.parts.view_height = v["height"].get<int>();
  o.parts.view_width = v["width"].get<int>();
  if (g.contains("options") && g["options"].contains("score_threshold") && g["options"]["score_threshold"].is_number())
    o.score_threshold = g["options"]["score_threshold"].get<float>();
  return o;
}

Result<SegmentationNetwork> build_segmentation(const ops::xnn::ThreadPool* xnnpack, const HeadOptions& heads) {
  Result<ModelFile> file = ModelFile::open(weights_path());
  if (!file) return file.error();
  const nlohmann::json seg = file->config()["seg"];
  std::vector<std::string_view> modules(std::begin(kSegmentationConvModules), std::end(kSegmentationConvModules));
  modules.insert(modules.end(), std::begin(kDetectionConvModules), std::end(kDetectionConvModules));
  const std::vector<std::string> convs = conv_weight_names(*file, modules);
  Result<WeightBlock> w = WeightBlock::load(std::move(*file), convs);
  if (!w) return w.error();
  SegmentationNetwork out{std::move(*w), Graph{}, {}, {}, {}, {}, {}};
  GraphBuilder b;
  Layers l{b, out.weights, xnnpack};
  Result<SegmentationFeatures> f = add_segmentation_features(l, seg);
  if (!f) return f.error();
  const TensorId levels[] = {f->p2, f->p3, f->p4, f->p5};
  Result<RpnOutputs> rpn = add_rpn(l, seg, levels);
  if (!rpn) return rpn.error();
  const TensorId pooled[] = {f->p2, f->p3, f->p4};  // seg_net.py's RoI heads read P2..P4
  Result<Detections> det = add_box_head(l, seg, pooled, *rpn, heads.score_threshold);
  if (!det) return det.error();
  Result<TensorId> probs = add_mask_head(l, seg, pooled, *det);
  if (!probs) return probs.error();
  Result<PartMasks> parts = add_part_masks(l, seg["image_size"].get<int>(), *det, *probs, heads.parts);
  if (!parts) return parts.error();
  for (TensorId id : {rpn->boxes, rpn->scores, rpn->count}) b.output(id);
  for (TensorId id : {det->boxes, det->scores, det->labels, det->count, *probs}) b.output(id);
  for (TensorId id : {parts->masks, parts->detection, parts->count}) b.output(id);
  for (TensorId id : {f->global, f->global_pool4, f->stride4, f->stride8, f->p2, f->p3, f->p4, f->p5}) b.output(id);
  if (f->has_mixture)
    for (TensorId id : {f->mixture.mu, f->mixture.sigma, f->mixture.rho, f->mixture.pi_logits, f->mixture.map})
      b.output(id);
  Result<Graph> g = b.build(ops::xnn::kReadPadBytes, out.weights.owned_bytes());
  if (!g) return g.error();
  out.graph = std::move(*g);
  out.features = *f;
  out.rpn = *rpn;
  out.detections = *det;
  out.mask_probs = *probs;
  out.parts = *parts;
  return out;
}

}  // namespace dfgap::engine::graph::testing
