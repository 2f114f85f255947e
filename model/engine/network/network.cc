#include "model/engine/network/network.h"

#include <algorithm>
#include <string>
#include <string_view>

#include "model/engine/graph/mask_head.h"
#include "model/engine/ops/xnnpack/operator.h"

namespace dfgap::engine::network {

using graph::GraphBuilder;
using graph::TensorId;

namespace {

bool has_stage(const ModelFile& file, const char* stage) {
  const auto& stages = file.stages();
  return std::find(stages.begin(), stages.end(), stage) != stages.end();
}

Result<nlohmann::json> stage_config(const WeightBlock& weights, const char* stage) {
  if (!has_stage(weights.file(), stage)) return Error{std::string("the model file has no ") + stage + " stage"};
  return weights.file().config()[stage];
}

}  // namespace

Result<WeightBlock> load_weights(ModelFile file, bool segmentation, bool pose) {
  std::vector<std::string_view> modules;
  if (segmentation) {
    if (!has_stage(file, "seg")) return Error{"the model file has no segmentation stage"};
    modules.insert(modules.end(), std::begin(graph::kSegmentationConvModules), std::end(graph::kSegmentationConvModules));
    modules.insert(modules.end(), std::begin(graph::kDetectionConvModules), std::end(graph::kDetectionConvModules));
  }
  if (pose) {
    if (!has_stage(file, "pose")) return Error{"the model file has no pose stage"};
    modules.insert(modules.end(), std::begin(graph::kPoseConvModules), std::end(graph::kPoseConvModules));
  }
  const std::vector<std::string> convs = graph::conv_weight_names(file, modules);
  return WeightBlock::load(std::move(file), convs);
}

Result<SegmentationGraph> build_segmentation(const WeightBlock& weights, const SegmentationOptions& options) {
  Result<nlohmann::json> seg = stage_config(weights, "seg");
  if (!seg) return seg.error();
  GraphBuilder b;
  graph::Layers l{b, weights, options.xnnpack, options.quantizable};
  Result<graph::SegmentationFeatures> f = graph::add_segmentation_features(l, *seg);
  if (!f) return f.error();
  const TensorId levels[] = {f->p2, f->p3, f->p4, f->p5};
  Result<graph::RpnOutputs> rpn = graph::add_rpn(l, *seg, levels);
  if (!rpn) return rpn.error();
  const TensorId pooled[] = {f->p2, f->p3, f->p4};  // seg_net.py's RoI heads read P2..P4
  Result<graph::Detections> det = graph::add_box_head(l, *seg, pooled, *rpn, options.score_threshold);
  if (!det) return det.error();
  Result<TensorId> probs = graph::add_mask_head(l, *seg, pooled, *det);
  if (!probs) return probs.error();
  SegmentationGraph out;
  out.image_size = static_cast<int>(b.shape(f->image)[1]);
  if (options.part_masks) {
    Result<graph::PartMasks> parts = graph::add_part_masks(l, out.image_size, *det, *probs, *options.part_masks);
    if (!parts) return parts.error();
    for (TensorId id : {parts->masks, parts->detection, parts->count}) b.output(id);
    out.parts = *parts;
  } else {
    b.output(*probs);
  }
  for (TensorId id : {det->scores, det->labels, det->count}) b.output(id);
  if (options.keep_intermediates) {
    for (TensorId id : {rpn->boxes, rpn->scores, rpn->count, det->boxes, *probs}) b.output(id);
    for (TensorId id : {f->global, f->global_pool4, f->stride4, f->stride8, f->p2, f->p3, f->p4, f->p5}) b.output(id);
    if (f->has_mixture)
      for (TensorId id : {f->mixture.mu, f->mixture.sigma, f->mixture.rho, f->mixture.pi_logits, f->mixture.map})
        b.output(id);
  }
  Result<graph::Graph> g = b.build(ops::xnn::kReadPadBytes, weights.owned_bytes());
  if (!g) return g.error();
  out.graph = std::move(*g);
  out.features = *f;
  out.rpn = *rpn;
  out.detections = *det;
  out.mask_probs = *probs;
  return out;
}

Result<PoseGraph> build_pose(const WeightBlock& weights, const PoseOptions& options) {
  Result<nlohmann::json> pose = stage_config(weights, "pose");
  if (!pose) return pose.error();
  if (options.max_parts < 1) return Error{"the pose stage needs room for at least one part"};
  const int p = options.max_parts;
  GraphBuilder b;
  PoseGraph out;
  if (options.camera) {
    const graph::CameraIntrinsics& cam = *options.camera;
    if (cam.width < 1 || cam.height < 1 || !(cam.fx > 0) || !(cam.fy > 0))
      return Error{"the pose stage's camera needs a size and focal lengths"};
    const graph::PartCropInputs in{b.input("image", {cam.height, cam.width, 3}, DType::kU8),
                                   b.input("masks", {p, cam.height, cam.width}, DType::kU8),
                                   b.input("classes", {p}, DType::kI32), b.input("count", {1}, DType::kI32)};
    Result<graph::PartCrops> c = graph::add_part_crops(b, *pose, cam, in);
    if (!c) return c.error();
    for (TensorId id : {c->source, c->count}) b.output(id);
    if (options.keep_intermediates) b.output(c->crops);
    out.frame = in;
    out.crops = *c;
    out.inputs = {c->crops, c->geometry, c->classes, c->count};
  } else {
    if (!pose->contains("crop_size") || !(*pose)["crop_size"].is_number_integer())
      return Error{"model config pose.crop_size missing"};
    const int64_t c = (*pose)["crop_size"].get<int64_t>();
    out.inputs = {b.input("pose.crop", Shape{p, c, c, 3}), b.input("pose.geometry", Shape{p, 4}),
                  b.input("pose.cls", Shape{p}, DType::kI32), b.input("pose.count", Shape{1}, DType::kI32)};
  }
  graph::Layers l{b, weights, options.xnnpack, options.quantizable};
  Result<graph::PoseOutputs> po = graph::add_pose(l, *pose, p, out.inputs);
  if (!po) return po.error();
  for (TensorId id : {po->rotation, po->translation, po->log_var_rot, po->log_var_t}) b.output(id);
  if (options.keep_intermediates)
    for (TensorId id : {po->vit.tokens, po->keypoints, po->depths, po->points, po->encoding}) b.output(id);
  Result<graph::Graph> g = b.build(ops::xnn::kReadPadBytes, weights.owned_bytes());
  if (!g) return g.error();
  out.graph = std::move(*g);
  out.outputs = *po;
  return out;
}

}  // namespace dfgap::engine::network
