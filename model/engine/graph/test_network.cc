#include "model/engine/graph/test_network.h"

#include "model/engine/graph/golden.h"
#include "model/engine/ops/xnnpack/operator.h"

namespace dfgap::engine::graph::testing {

Result<SegmentationNetwork> build_segmentation(const ops::xnn::ThreadPool* xnnpack, const std::string& model) {
  Result<ModelFile> file = ModelFile::open(model.empty() ? weights_path() : model);
  if (!file) return file.error();
  const nlohmann::json seg = file->config()["seg"];
  const std::vector<std::string> convs = conv_weight_names(*file, kSegmentationConvModules);
  Result<WeightBlock> w = WeightBlock::load(std::move(*file), convs);
  if (!w) return w.error();
  SegmentationNetwork out{std::move(*w), Graph{}, {}, {}};
  GraphBuilder b;
  Layers l{b, out.weights, xnnpack};
  Result<SegmentationFeatures> f = add_segmentation_features(l, seg);
  if (!f) return f.error();
  const TensorId levels[] = {f->p2, f->p3, f->p4, f->p5};
  Result<RpnOutputs> rpn = add_rpn(l, seg, levels);
  if (!rpn) return rpn.error();
  for (TensorId id : {rpn->boxes, rpn->scores, rpn->count}) b.output(id);
  for (TensorId id : {f->global, f->global_pool4, f->stride4, f->stride8, f->p2, f->p3, f->p4, f->p5}) b.output(id);
  if (f->has_mixture)
    for (TensorId id : {f->mixture.mu, f->mixture.sigma, f->mixture.rho, f->mixture.pi_logits, f->mixture.map})
      b.output(id);
  Result<Graph> g = b.build(ops::xnn::kReadPadBytes, out.weights.owned_bytes());
  if (!g) return g.error();
  out.graph = std::move(*g);
  out.features = *f;
  out.rpn = *rpn;
  return out;
}

}  // namespace dfgap::engine::graph::testing
