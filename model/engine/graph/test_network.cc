#include "model/engine/graph/test_network.h"

#include "model/engine/graph/golden.h"
#include "model/engine/network/network.h"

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

Result<SegmentationNetwork> build_segmentation(const ops::xnn::ThreadPool* xnnpack, const HeadOptions& heads,
                                               const std::string& model) {
  Result<ModelFile> file = ModelFile::open(model.empty() ? weights_path() : model);
  if (!file) return file.error();
  Result<WeightBlock> w = network::load_weights(std::move(*file), true, false);
  if (!w) return w.error();
  SegmentationNetwork out{std::move(*w), Graph{}, {}, {}, {}, {}, {}};
  network::SegmentationOptions o;
  o.xnnpack = xnnpack;
  o.score_threshold = heads.score_threshold;
  o.part_masks = heads.parts;
  o.keep_intermediates = true;
  Result<network::SegmentationGraph> net = network::build_segmentation(out.weights, o);
  if (!net) return net.error();
  out.graph = std::move(net->graph);
  out.features = net->features;
  out.rpn = net->rpn;
  out.detections = net->detections;
  out.mask_probs = net->mask_probs;
  out.parts = *net->parts;
  return out;
}

}  // namespace dfgap::engine::graph::testing
