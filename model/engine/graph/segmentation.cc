#include "model/engine/graph/segmentation.h"

#include <string>

namespace dfgap::engine::graph {
namespace {

// seg_net.IMAGE_MEAN / IMAGE_STD.
constexpr float kImageMean[3] = {0.485f, 0.456f, 0.406f};
constexpr float kImageStd[3] = {0.229f, 0.224f, 0.225f};

// seg_net._conv_bn_relu: Conv2d (no bias) k x k, padding k / 2, BatchNorm2d, ReLU.
Result<TensorId> conv_bn_relu(Layers& l, const std::string& m, TensorId x, int stride = 1) {
  ops::Conv2dParams p;
  p.pad_top = p.pad_bottom = p.pad_left = p.pad_right = 1;
  p.stride_h = p.stride_w = stride;
  p.relu = true;
  return l.conv(m + ".0", m + ".1", x, p);
}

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
  f.has_mixture = seg.value("mpm", false);
  TensorId fuse_in = f.global_pool4;
  if (f.has_mixture) {
    Result<MixtureOutputs> m = add_mixture(l, "seg.mpm", f.global_pool4);
    if (!m) return m.error();
    f.mixture = *m;
    Result<TensorId> cat = l.concat(f.global_pool4, m->features);
    if (!cat) return cat.error();
    fuse_in = *cat;
  }
  Result<TensorId> fused = conv_bn_relu(l, "seg.fuse", fuse_in);
  if (!fused) return fused.error();
  f.fused = *fused;
  Result<TensorId> in2 = l.concat(f.stride4, f.fused);
  if (!in2) return in2.error();
  Result<TensorId> p2 = conv_bn_relu(l, "seg.lateral2", *in2);
  if (!p2) return p2.error();
  Result<TensorId> fused8 = l.avg_pool(2, f.fused);
  if (!fused8) return fused8.error();
  Result<TensorId> in3 = l.concat(f.stride8, *fused8);
  if (!in3) return in3.error();
  Result<TensorId> p3 = conv_bn_relu(l, "seg.lateral3", *in3);
  if (!p3) return p3.error();
  Result<TensorId> p4 = conv_bn_relu(l, "seg.down4", *p3, 2);
  if (!p4) return p4.error();
  Result<TensorId> p5 = l.max_pool2(*p4);
  if (!p5) return p5.error();
  f.p2 = *p2;
  f.p3 = *p3;
  f.p4 = *p4;
  f.p5 = *p5;
  return f;
}

}  // namespace dfgap::engine::graph
