#include "model/engine/graph/segmentation.h"

namespace dfgap::engine::graph {
namespace {

// seg_net.IMAGE_MEAN / IMAGE_STD.
constexpr float kImageMean[3] = {0.485f, 0.456f, 0.406f};
constexpr float kImageStd[3] = {0.229f, 0.224f, 0.225f};

}  // namespace

Result<SegmentationFeatures> add_segmentation_features(Layers& l, const nlohmann::json& seg) {
  if (!seg.is_object() || !seg.contains("image_size") || !seg["image_size"].is_number_integer() ||
      !seg.contains("norm_eps") || !seg["norm_eps"].is_number())
    return Error{"config seg: needs image_size (integer) and norm_eps (number)"};
  const int64_t size = seg["image_size"].get<int64_t>();
  if (size <= 0 || size % 32) return Error{"config seg.image_size: must be a positive multiple of 32"};
  const float eps = seg["norm_eps"].get<float>();
  SegmentationFeatures f{};
  f.image = l.graph.input("seg.image", Shape{1, size, size, 3});
  // The caller's image is read only by the first step, so it is normalised in place.
  l.normalize(f.image, kImageMean, kImageStd, 3);
  Result<RollingUNetOutputs> b = add_rolling_unet(l, "seg.backbone", eps, f.image);
  if (!b) return b.error();
  Result<TensorId> pooled = l.avg_pool(4, b->global);
  if (!pooled) return pooled.error();
  f.global = b->global;
  f.global_pool4 = *pooled;
  f.stride4 = b->stride4;
  f.stride8 = b->stride8;
  return f;
}

}  // namespace dfgap::engine::graph
