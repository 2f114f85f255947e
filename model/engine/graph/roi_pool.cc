#include "model/engine/graph/roi_pool.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#include "model/engine/detect/roi_align.h"
#include "model/engine/graph/live_rows.h"

namespace dfgap::engine::graph {

Result<TensorId> add_roi_pool(Layers& l, const std::string& name, std::span<const TensorId> levels, int image_size,
                              TensorId boxes, TensorId count, int pooled) {
  if (levels.size() != kRoiLevels) return Error{name + ": needs " + std::to_string(kRoiLevels) + " pyramid levels"};
  const Shape b = l.graph.shape(boxes);
  if (b.rank != 2 || b[1] != 4 || b[0] < 1) return Error{name + ": boxes must be [rows, 4]"};
  const int64_t channels = l.graph.shape(levels[0])[3];
  std::array<float, kRoiLevels> scales{};
  for (size_t i = 0; i < levels.size(); ++i) {
    const Shape s = l.graph.shape(levels[i]);
    if (s.rank != 4 || s[0] != 1 || s[3] != channels || s[1] != s[2])
      return Error{name + ": pyramid level " + l.graph.name(levels[i]) + " must be [1, H, H, " +
                   std::to_string(channels) + "]"};
    // MultiScaleRoIAlign's infer_scale; levels must halve, as its LevelMapper assumes
    scales[i] = std::exp2(std::round(std::log2(static_cast<float>(s[1]) / static_cast<float>(image_size))));
    if (i > 0 && scales[i] != scales[i - 1] / 2) return Error{name + ": pyramid levels must halve in size"};
  }
  const TensorId y = l.graph.tensor(name, Shape{b[0], pooled, pooled, channels});
  std::vector<TensorId> reads(levels.begin(), levels.end());
  reads.insert(reads.end(), {boxes, count});
  l.graph.step_at_build(name, reads, {y}, [=](std::span<const Tensor> v) -> Result<Step> {
    const Tensor &cv = v[static_cast<size_t>(count)], &bv = v[static_cast<size_t>(boxes)], &yv = v[static_cast<size_t>(y)];
    if (cv.dtype != DType::kI32 || !(cv.shape == Shape{1})) return Error{name + ": the count must be int32 [1]"};
    std::array<detect::FeatureMap, kRoiLevels> maps;
    for (size_t i = 0; i < kRoiLevels; ++i) {
      const Tensor& t = v[static_cast<size_t>(reads[i])];
      maps[i] = {t.as<const float>(), static_cast<int>(t.shape[1]), static_cast<int>(t.shape[2]),
                 static_cast<int>(t.shape[3]), scales[i]};
    }
    const auto* box = bv.as<const detect::Box>();
    float* out = yv.as<float>();
    const int64_t rows = bv.shape[0];
    const size_t per_box = static_cast<size_t>(yv.shape.elements() / rows);
    return Step([=](std::span<const Tensor>) {
      const auto n = static_cast<size_t>(live_rows(cv, rows));
      detect::multiscale_roi_align(maps, {box, n}, pooled, kRoiSamplingRatio, out);
      // the dense layers after may run on the whole batch (XNNPACK): finite rows past the count
      std::fill(out + n * per_box, out + static_cast<size_t>(rows) * per_box, 0.0f);
      return Status::Ok();
    });
  });
  return y;
}

}  // namespace dfgap::engine::graph
