#include "model/engine/graph/pose_test_network.h"

#include <cstring>

#include "model/engine/graph/golden.h"
#include "model/engine/network/network.h"

namespace dfgap::engine::graph::testing {

Result<PoseNetwork> build_pose(int max_parts, const ops::xnn::ThreadPool* xnnpack, const std::string& model) {
  Result<ModelFile> file = ModelFile::open(model.empty() ? weights_path() : model);
  if (!file) return file.error();
  Result<WeightBlock> w = network::load_weights(std::move(*file), false, true);
  if (!w) return w.error();
  const nlohmann::json pose = w->file().config()["pose"];
  PoseNetwork out{std::move(*w), Graph{}, pose, {}, {}};
  network::PoseOptions o;
  o.xnnpack = xnnpack;
  o.max_parts = max_parts;
  o.keep_intermediates = true;
  Result<network::PoseGraph> net = network::build_pose(out.weights, o);
  if (!net) return net.error();
  out.graph = std::move(net->graph);
  out.inputs = net->inputs;
  out.outputs = net->outputs;
  return out;
}

Status load_parts_nhwc(const ModelFile& golden, const std::string& name, const Tensor& into) {
  Result<Tensor> t = golden.tensor(name);
  if (!t) return t.error();
  const Shape& s = into.shape;
  if (t->dtype != DType::kF32 || t->shape.rank != 4 || s.rank != 4 || t->shape[0] > s[0] ||
      !(Shape{t->shape[1], t->shape[2], t->shape[3]} == Shape{s[3], s[1], s[2]}))
    return Error{name + ": golden shape does not match the graph's NHWC view"};
  const int64_t h = s[1], w = s[2], c = s[3];
  for (int64_t p = 0; p < t->shape[0]; ++p) {
    const float* src = t->as<const float>() + p * c * h * w;
    float* dst = into.as<float>() + p * h * w * c;
    for (int64_t ch = 0; ch < c; ++ch)
      for (int64_t i = 0; i < h * w; ++i) dst[i * c + ch] = src[ch * h * w + i];
  }
  return Status::Ok();
}

Result<int> load_pose_inputs(const ModelFile& golden, const PoseNetwork& net) {
  const Graph& g = net.graph;
  if (Status s = load_parts_nhwc(golden, "pose.view0.crop", g.tensor(net.inputs.crops)); !s) return s.error();
  Result<Tensor> geo = golden.tensor("pose.view0.geometry");
  if (!geo) return geo.error();
  Result<Tensor> cls = golden.tensor("pose.view0.cls");
  if (!cls) return cls.error();
  const int64_t parts = cls->shape[0];
  if (cls->dtype != DType::kI32 || !(geo->shape == Shape{parts, 4}) || parts > g.tensor(net.inputs.classes).shape[0])
    return Error{"golden pose inputs: cls / geometry shapes, or more parts than the graph holds"};
  std::memcpy(g.tensor(net.inputs.geometry).data, geo->data, geo->bytes());
  std::memcpy(g.tensor(net.inputs.classes).data, cls->data, cls->bytes());
  *g.tensor(net.inputs.count).as<int32_t>() = static_cast<int32_t>(parts);
  return static_cast<int>(parts);
}

}  // namespace dfgap::engine::graph::testing
