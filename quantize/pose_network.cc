#include "quantize/pose_network.h"

#include "model/engine/ops/xnnpack/operator.h"

namespace dfgap::quantize {

Result<PoseNetwork> build_pose_network(const std::string& model_path, const engine::ops::xnn::ThreadPool* pool,
                                       const engine::graph::CameraIntrinsics& camera, int max_parts,
                                       bool accept_int8) {
  using namespace engine::graph;
  using engine::DType;
  using engine::Shape;
  Result<engine::ModelFile> file = engine::ModelFile::open(model_path);
  if (!file) return file.error();
  if (!accept_int8 && (file->header().flags & engine::kFlagQuantized))
    return Error{model_path + ": already quantized (the quantizer takes a float model)"};
  if (!file->config().contains("pose")) return Error{model_path + ": no pose stage"};
  if (max_parts < 1) return Error{"the pose stage needs room for at least one part"};
  if (camera.width < 1 || camera.height < 1 || !(camera.fx > 0) || !(camera.fy > 0))
    return Error{"the calibration camera needs a size and focal lengths"};
  const nlohmann::json pose = file->config()["pose"];
  const std::vector<std::string> convs = conv_weight_names(*file, kPoseConvModules);
  Result<engine::WeightBlock> w = engine::WeightBlock::load(std::move(*file), convs);
  if (!w) return w.error();
  PoseNetwork net;
  net.weights = std::make_unique<engine::WeightBlock>(std::move(*w));
  net.max_parts = max_parts;
  GraphBuilder b;
  const int h = camera.height, wd = camera.width;
  net.inputs = {b.input("image", Shape{h, wd, 3}, DType::kU8), b.input("masks", Shape{max_parts, h, wd}, DType::kU8),
                b.input("classes", Shape{max_parts}, DType::kI32), b.input("count", Shape{1}, DType::kI32)};
  Result<PartCrops> crops = add_part_crops(b, pose, camera, net.inputs);
  if (!crops) return crops.error();
  Layers l{b, *net.weights, pool, &net.layers};
  Result<PoseOutputs> p =
      add_pose(l, pose, max_parts, {crops->crops, crops->geometry, crops->classes, crops->count});
  if (!p) return p.error();
  for (TensorId id : {crops->crops, crops->count, p->vit.tokens, p->keypoints, p->depths, p->points, p->encoding,
                      p->rotation, p->translation, p->log_var_rot, p->log_var_t})
    b.output(id);
  Result<Graph> g = b.build(engine::ops::xnn::kReadPadBytes, net.weights->owned_bytes());
  if (!g) return g.error();
  net.graph = std::move(*g);
  net.crops = *crops;
  net.pose = *p;
  return net;
}

}  // namespace dfgap::quantize
