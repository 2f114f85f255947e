#include "quantize/pose_network.h"

#include "model/engine/network/network.h"

namespace dfgap::quantize {

Result<PoseNetwork> build_pose_network(const std::string& model_path, const engine::ops::xnn::ThreadPool* pool,
                                       const engine::graph::CameraIntrinsics& camera, int max_parts,
                                       bool accept_int8) {
  Result<engine::ModelFile> file = engine::ModelFile::open(model_path);
  if (!file) return file.error();
  if (!accept_int8 && (file->header().flags & engine::kFlagQuantized))
    return Error{model_path + ": already quantized (the quantizer takes a float model)"};
  Result<engine::WeightBlock> w = engine::network::load_weights(std::move(*file), false, true);
  if (!w) return with_context(model_path, w.error());
  PoseNetwork net;
  net.weights = std::make_unique<engine::WeightBlock>(std::move(*w));
  net.max_parts = max_parts;
  engine::network::PoseOptions o;
  o.xnnpack = pool;
  o.max_parts = max_parts;
  o.camera = camera;
  o.quantizable = &net.layers;
  o.keep_intermediates = true;
  Result<engine::network::PoseGraph> g = engine::network::build_pose(*net.weights, o);
  if (!g) return g.error();
  net.graph = std::move(g->graph);
  net.inputs = *g->frame;
  net.crops = *g->crops;
  net.pose = g->outputs;
  return net;
}

}  // namespace dfgap::quantize
