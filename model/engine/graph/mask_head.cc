#include "model/engine/graph/mask_head.h"

#include <algorithm>
#include <memory>

#include "model/engine/detect/mask_head.h"
#include "model/engine/detect/xnnpack/mask_head.h"
#include "model/engine/graph/backend.h"
#include "model/engine/graph/live_rows.h"
#include "model/engine/graph/roi_pool.h"

namespace dfgap::engine::graph {
namespace {

constexpr int kMaskPooled = 14;  // seg_net.py's mask_pool output_size

Result<Tensor> bias_of(const Layers& l, const std::string& module, int64_t channels) {
  Result<Tensor> b = l.weight(module + ".bias");
  if (!b) return b.error();
  if (!(b->shape == Shape{channels})) return Error{module + ".bias: expected " + std::to_string(channels) + " values"};
  return b;
}

}  // namespace

Result<TensorId> add_mask_head(Layers& l, const nlohmann::json& seg, std::span<const TensorId> levels,
                               const Detections& det) {
  if (!seg.contains("image_size") || !seg["image_size"].is_number_integer() || seg["image_size"].get<int>() <= 0)
    return Error{"config seg.image_size: needs a positive integer"};
  const std::string m = "seg.roi_heads.";
  Result<TensorId> x = add_roi_pool(l, "seg.det.mask_roi_align", levels, seg["image_size"].get<int>(), det.boxes,
                                    det.count, kMaskPooled);
  if (!x) return x.error();
  ops::Conv2dParams conv3;
  conv3.pad_top = conv3.pad_bottom = conv3.pad_left = conv3.pad_right = 1;  // MaskRCNNHeads' dilation 1
  conv3.relu = true;
  // MaskRCNNHeads names its layers 0, 1, ... (each a Conv2dNormActivation: conv "<i>.0")
  int layers = 0;
  for (; l.weights.file().find(m + "mask_head." + std::to_string(layers) + ".0.weight") != nullptr; ++layers) {
    const std::string conv = m + "mask_head." + std::to_string(layers) + ".0";
    Result<DenseWeights> w = dense_weights(l, conv, 4);
    if (!w) return w.error();
    x = live_rows_conv(l, "seg.det.mask_head." + std::to_string(layers), *w, *x, det.count, conv3);
    if (!x) return x.error();
  }
  if (layers == 0) return Error{m + "mask_head: no layers (" + m + "mask_head.0.0.weight)"};

  // conv5_mask: ConvTranspose2d(c, c, 2, stride 2), stored IOHW; converted once to OHWI.
  const std::string up = m + "mask_predictor.conv5_mask";
  Result<Tensor> wt = l.weight(up + ".weight");
  if (!wt) return wt.error();
  const int64_t cin = l.graph.shape(*x)[3];
  if (wt->shape.rank != 4 || wt->shape[0] != cin || wt->shape[2] != 2 || wt->shape[3] != 2)
    return Error{up + ".weight: needs [" + std::to_string(cin) + ", out, 2, 2] (ConvTranspose2d, IOHW)"};
  const int64_t cup = wt->shape[1];
  Result<Tensor> bup = bias_of(l, up, cup);
  if (!bup) return bup.error();
  float* wup = l.graph.weights(static_cast<size_t>(wt->shape.elements()));
  detect::deconv_weight_from_torch(wt->as<const float>(), static_cast<int>(cin), static_cast<int>(cup), wup);
  const Shape xs = l.graph.shape(*x);
  const int64_t rows = xs[0], side = xs[1];
  const TensorId in = *x, count = det.count;
  const TensorId upsampled = l.graph.tensor("seg.det.conv5_mask", Shape{rows, 2 * side, 2 * side, cup});
  const float* bias_up = bup->as<const float>();
  const Tensor wup_t{DType::kF32, Shape{cup, 2, 2, cin}, wup, {}};
  const Tensor bup_t = *bup;
  const ops::xnn::ThreadPool* pool = l.xnnpack;
  l.graph.step_at_build("seg.det.conv5_mask", {in, count}, {upsampled}, [=](std::span<const Tensor> v) -> Result<Step> {
    const Tensor &xv = v[static_cast<size_t>(in)], &yv = v[static_cast<size_t>(upsampled)];
    const Tensor& cv = v[static_cast<size_t>(count)];
    if (cv.dtype != DType::kI32 || !(cv.shape == Shape{1})) return Error{"seg.det.conv5_mask: bad detection count"};
    if (pool != nullptr) {  // the whole batch, as live_rows_conv on XNNPACK
      Result<ops::xnn::Operator> op = detect::xnn::deconv2x2_relu(*pool, xv, wup_t, bup_t, yv);
      if (!op) return with_context("seg.det.conv5_mask", op.error());
      return operator_step(std::move(*op));
    }
    const float* src = xv.as<const float>();
    float* dst = yv.as<float>();
    const auto in_row = static_cast<size_t>(side * side * cin), out_row = 4 * static_cast<size_t>(side * side * cup);
    return Step([=](std::span<const Tensor>) {
      const auto n = static_cast<size_t>(live_rows(cv, rows));
      for (size_t r = 0; r < n; ++r)
        detect::deconv2x2_relu(src + r * in_row, static_cast<int>(side), static_cast<int>(side), static_cast<int>(cin),
                               wup, bias_up, static_cast<int>(cup), dst + r * out_row);
      std::fill(dst + n * out_row, dst + static_cast<size_t>(rows) * out_row, 0.0f);
      return Status::Ok();
    });
  });

  const std::string fcn = m + "mask_predictor.mask_fcn_logits";
  Result<DenseWeights> wl = dense_weights(l, fcn, 4);
  if (!wl) return wl.error();
  Result<TensorId> logits = live_rows_conv(l, "seg.det.mask_fcn_logits", *wl, upsampled, count, {});
  if (!logits) return logits.error();

  const Shape ls = l.graph.shape(*logits);
  const int64_t mside = ls[1], classes = ls[3];
  const TensorId lg = *logits, labels = det.labels;
  const TensorId probs = l.graph.tensor("seg.det.mask_probs", Shape{rows, mside, mside});
  l.graph.step_at_build("seg.det.mask_probs", {lg, labels, count}, {probs}, [=](std::span<const Tensor> v) -> Result<Step> {
    const Tensor &lv = v[static_cast<size_t>(labels)], &cv = v[static_cast<size_t>(count)];
    if (cv.dtype != DType::kI32 || !(cv.shape == Shape{1}) || lv.dtype != DType::kI32 || !(lv.shape == Shape{rows}))
      return Error{"seg.det.mask_probs: bad detection count or labels"};
    const float* src = v[static_cast<size_t>(lg)].as<const float>();
    float* dst = v[static_cast<size_t>(probs)].as<float>();
    const int32_t* label = lv.as<const int32_t>();
    const auto in_row = static_cast<size_t>(mside * mside * classes), out_row = static_cast<size_t>(mside * mside);
    return Step([=](std::span<const Tensor>) {
      const auto n = static_cast<size_t>(live_rows(cv, rows));
      for (size_t r = 0; r < n; ++r) {
        // postprocess_detections' labels are 1..classes - 1; clamped so a bad row cannot read out of bounds
        const int k = std::clamp<int>(label[r], 0, static_cast<int>(classes) - 1);
        detect::mask_probabilities(src + r * in_row, static_cast<int>(mside), static_cast<int>(classes), k,
                                   dst + r * out_row);
      }
      std::fill(dst + n * out_row, dst + static_cast<size_t>(rows) * out_row, 0.0f);
      return Status::Ok();
    });
  });
  return probs;
}

}  // namespace dfgap::engine::graph
