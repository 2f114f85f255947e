#include "app/edge/perception.h"

#include "app/edge/area_resize.h"
#include "app/edge/clock.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <numbers>
#include <sstream>


#include "model/engine/graph/part_crops.h"
#include "model/engine/graph/part_masks.h"
#include "model/engine/graph/pose.h"
#include "model/engine/graph/segmentation.h"
#include "model/engine/model_file.h"
#include "model/engine/network/network.h"
#include "model/engine/ops/xnnpack/thread_pool.h"
#include "model/engine/weight_block.h"

namespace dfgap::edge {

using namespace engine;
using namespace engine::graph;


struct Perception::Impl {
  PerceptionOptions options;
  std::optional<ops::xnn::ThreadPool> pool;
  std::optional<WeightBlock> weights;  // read by both graphs: declared before them, so it outlives them
  Graph seg;
  SegmentationFeatures features;
  Detections det;
  PartMasks parts;
  int input_size = 0;
  std::optional<AreaResizer> resizer;
  std::vector<uint8_t> resized;  // [S, S, 3], allocated once

  bool pose_built = false;
  Graph pose;
  PartCropInputs pose_in;
  PartCrops crops;
  PoseOutputs pose_out;
  std::string model_name;
};

Perception::Perception(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Perception::~Perception() = default;

bool Perception::has_pose() const { return impl_->pose_built; }
int Perception::input_size() const { return impl_->input_size; }

std::string Perception::describe() const {
  std::ostringstream o;
  o << impl_->model_name << ": segmentation " << impl_->seg.steps() << " steps, arena "
    << impl_->seg.plan().arena_bytes << " bytes";
  if (impl_->pose_built)
    o << "; pose " << impl_->pose.steps() << " steps, arena " << impl_->pose.plan().arena_bytes << " bytes";
  else
    o << "; no pose stage";
  o << "; " << (impl_->pool ? "XNNPACK, " + std::to_string(impl_->pool->threads()) + " threads" : "reference kernels");
  o << "; input " << impl_->input_size << "x" << impl_->input_size << ", frames " << impl_->options.width << "x"
    << impl_->options.height;
  if (!impl_->resizer->allocation_free()) o << " (an integer or upscaling resize: cv::resize, which allocates per frame)";
  return o.str();
}

Result<std::unique_ptr<Perception>> Perception::create(const PerceptionOptions& options) {
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->model_name = options.model.string();
  if (options.width <= 0 || options.height <= 0) return Error{"perception: the frame size is not known"};
  Result<ModelFile> file = ModelFile::open(options.model);
  if (!file) return file.error();
  const auto& stages = file->stages();
  if (std::find(stages.begin(), stages.end(), "seg") == stages.end())
    return Error{options.model.string() + ": no segmentation stage"};
  const bool pose_stage = std::find(stages.begin(), stages.end(), "pose") != stages.end();
  const bool build_pose = pose_stage && options.intrinsics.has_value();
  const nlohmann::json seg = file->config()["seg"];
  if (!seg.contains("image_size") || !seg["image_size"].is_number_integer())
    return Error{options.model.string() + ": config seg.image_size missing"};
  impl->input_size = seg["image_size"].get<int>();

  Result<WeightBlock> w = network::load_weights(std::move(*file), true, build_pose);
  if (!w) return with_context(options.model.string(), w.error());
  impl->weights.emplace(std::move(*w));
  if (options.threads > 0) {
    Result<ops::xnn::ThreadPool> p = ops::xnn::ThreadPool::create(static_cast<size_t>(options.threads));
    if (!p) return p.error();
    impl->pool.emplace(std::move(*p));
  }
  const ops::xnn::ThreadPool* pool = impl->pool ? &*impl->pool : nullptr;

  network::SegmentationOptions so;
  so.xnnpack = pool;
  if (options.score_threshold) so.score_threshold = static_cast<float>(*options.score_threshold);
  so.part_masks = PartMaskOptions{options.max_parts, options.height, options.width};
  Result<network::SegmentationGraph> seg_graph = network::build_segmentation(*impl->weights, so);
  if (!seg_graph) return seg_graph.error();
  impl->seg = std::move(seg_graph->graph);
  impl->features = seg_graph->features;
  impl->det = seg_graph->detections;
  impl->parts = *seg_graph->parts;
  if (build_pose) {
    const auto& k = *options.intrinsics;
    network::PoseOptions po;
    po.xnnpack = pool;
    po.max_parts = options.max_parts;
    po.camera = CameraIntrinsics{options.width, options.height, k[0], k[1], k[2], k[3]};
    Result<network::PoseGraph> pose_graph = network::build_pose(*impl->weights, po);
    if (!pose_graph) return pose_graph.error();
    impl->pose = std::move(pose_graph->graph);
    impl->pose_in = *pose_graph->frame;
    impl->crops = *pose_graph->crops;
    impl->pose_out = pose_graph->outputs;
    impl->pose_built = true;
  }
  impl->resizer.emplace(options.width, options.height, impl->input_size, impl->input_size);
  impl->resized.assign(size_t(impl->input_size) * size_t(impl->input_size) * 3, 0);
  return std::unique_ptr<Perception>(new Perception(std::move(impl)));
}

Status Perception::run(std::span<const uint8_t> rgb, FrameResult& out) {
  Impl& m = *impl_;
  const int h = m.options.height, w = m.options.width, s = m.input_size;
  if (rgb.size() != size_t(h) * size_t(w) * 3 || out.width != w || out.height != h)
    return Error{"perception: frame of the wrong size"};
  const int64_t t0 = monotonic_ns();
  m.resizer->resize(rgb, m.resized);
  float* input = m.seg.tensor(m.features.image).as<float>();
  const uint8_t* px = m.resized.data();
  for (size_t i = 0, n = size_t(s) * size_t(s) * 3; i < n; ++i) input[i] = static_cast<float>(px[i]) / 255.0f;
  const int64_t t1 = monotonic_ns();
  if (Status st = m.seg.run(); !st) return st;
  const int64_t t2 = monotonic_ns();

  const int count = *m.seg.tensor(m.parts.count).as<int32_t>();
  const int32_t* rows = m.seg.tensor(m.parts.detection).as<int32_t>();
  const int32_t* labels = m.seg.tensor(m.det.labels).as<int32_t>();
  const float* scores = m.seg.tensor(m.det.scores).as<float>();
  const size_t plane = size_t(h) * size_t(w);
  std::memcpy(out.masks.data(), m.seg.tensor(m.parts.masks).data, size_t(count) * plane);
  out.count = count;
  for (int i = 0; i < count; ++i) {
    PartResult& p = out.parts[size_t(i)];
    p = PartResult{};
    p.part_class = labels[rows[i]] - 1;  // torchvision's labels count the background as 0
    p.score = scores[rows[i]];
  }
  int64_t t3 = t2;
  if (m.pose_built && count > 0) {
    std::memcpy(m.pose.tensor(m.pose_in.image).data, rgb.data(), rgb.size());
    std::memcpy(m.pose.tensor(m.pose_in.masks).data, out.masks.data(), size_t(count) * plane);
    int32_t* classes = m.pose.tensor(m.pose_in.classes).as<int32_t>();
    for (int i = 0; i < count; ++i) classes[i] = out.parts[size_t(i)].part_class;
    *m.pose.tensor(m.pose_in.count).as<int32_t>() = count;
    if (Status st = m.pose.run(); !st) return st;
    const int crops = *m.pose.tensor(m.crops.count).as<int32_t>();
    const int32_t* source = m.pose.tensor(m.crops.source).as<int32_t>();
    const float* R = m.pose.tensor(m.pose_out.rotation).as<float>();
    const float* t = m.pose.tensor(m.pose_out.translation).as<float>();
    const float* lv_r = m.pose.tensor(m.pose_out.log_var_rot).as<float>();
    const float* lv_t = m.pose.tensor(m.pose_out.log_var_t).as<float>();
    for (int j = 0; j < crops; ++j) {
      PartResult& p = out.parts[size_t(source[j])];
      p.has_pose = true;
      std::copy(R + 9 * j, R + 9 * j + 9, p.rotation.begin());
      std::copy(t + 3 * j, t + 3 * j + 3, p.translation.begin());
      // pose_stage.py: the predicted RMS errors are exp(log_var / 2).
      p.sigma_rotation_deg = static_cast<float>(std::exp(0.5 * double(lv_r[j])) * 180.0 / std::numbers::pi);
      p.sigma_translation_m = static_cast<float>(std::exp(0.5 * double(lv_t[j])));
    }
    t3 = monotonic_ns();
  }
  out.times.preprocess = t1 - t0;
  out.times.segmentation = t2 - t1;
  out.times.pose = t3 - t2;
  return Status::Ok();
}

}  // namespace dfgap::edge
