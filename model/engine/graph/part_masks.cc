#include "model/engine/graph/part_masks.h"

#include <algorithm>

#include "model/engine/detect/paste_mask.h"
#include "model/engine/graph/live_rows.h"

namespace dfgap::engine::graph {

Result<PartMasks> add_part_masks(Layers& l, int image_size, const Detections& det, TensorId mask_probs,
                                 const PartMaskOptions& o) {
  const int height = o.view_height > 0 ? o.view_height : image_size;
  const int width = o.view_width > 0 ? o.view_width : image_size;
  if (o.max_parts <= 0 || o.view_height < 0 || o.view_width < 0 || image_size <= 0)
    return Error{"seg.det.paste_masks: max_parts and the sizes must be positive"};
  const Shape ps = l.graph.shape(mask_probs);
  const int64_t rows = l.graph.shape(det.boxes)[0];
  if (ps.rank != 3 || ps[0] != rows || ps[1] != ps[2])
    return Error{"seg.det.paste_masks: mask probabilities must be [detections, M, M]"};
  const int64_t parts = std::min<int64_t>(o.max_parts, rows), m = ps[1];
  PartMasks out{};
  out.masks = l.graph.tensor("seg.det.part_masks", Shape{parts, height, width}, DType::kU8);
  out.detection = l.graph.tensor("seg.det.part_detection", Shape{parts}, DType::kI32);
  out.count = l.graph.tensor("seg.det.part_count", Shape{1}, DType::kI32);
  const PartMasks p = out;
  const Detections d = det;
  l.graph.step_at_build(
      "seg.det.paste_masks", {d.boxes, d.count, mask_probs}, {p.masks, p.detection, p.count},
      [=](std::span<const Tensor> v) -> Result<Step> {
        const Tensor& cv = at(v, d.count);
        if (cv.dtype != DType::kI32 || !(cv.shape == Shape{1})) return Error{"seg.det.paste_masks: bad detection count"};
        const auto* boxes = at(v, d.boxes).as<const detect::Box>();
        const float* probs = at(v, mask_probs).as<const float>();
        auto* masks = at(v, p.masks).as<uint8_t>();
        auto* index = at(v, p.detection).as<int32_t>();
        auto* count = at(v, p.count).as<int32_t>();
        const size_t plane = static_cast<size_t>(height) * static_cast<size_t>(width);
        const auto per_mask = static_cast<size_t>(m * m);
        return Step([=](std::span<const Tensor>) {
          const auto n = static_cast<size_t>(live_rows(cv, rows));
          size_t kept = 0;
          for (size_t j = 0; j < n && kept < static_cast<size_t>(parts); ++j) {
            uint8_t* mask = masks + kept * plane;
            // an empty mask gives no crop (crop.mask_box): the next detection takes its place
            if (!detect::paste_mask(probs + j * per_mask, static_cast<int>(m),
                                    detect::box_to_view(boxes[j], image_size, height, width), height, width,
                                    kMaskThreshold, mask))
              continue;
            index[kept++] = static_cast<int32_t>(j);
          }
          *count = static_cast<int32_t>(kept);
          return Status::Ok();
        });
      });
  return out;
}

}  // namespace dfgap::engine::graph
