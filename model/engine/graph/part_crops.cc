#include "model/engine/graph/part_crops.h"

#include <string>

#include "model/engine/detect/crop_geometry.h"
#include "model/engine/detect/part_crop.h"

namespace dfgap::engine::graph {

Result<PartCrops> add_part_crops(GraphBuilder& b, const nlohmann::json& pose, const CameraIntrinsics& camera,
                                 const PartCropInputs& in) {
  int size = 0;
  double context = 0, gain = 0, min_side = detect::kMinCropSide;
  try {
    size = pose.at("crop_size").get<int>();
    context = pose.at("crop_context").get<double>();
    gain = pose.at("outside_mask_gain").get<double>();
    if (pose.contains("min_crop_side")) min_side = pose.at("min_crop_side").get<double>();
  } catch (const nlohmann::json::exception& e) {
    return Error{std::string("pose config: ") + e.what()};
  }
  if (size < 1 || !(context > 0) || !(min_side > 0))
    return Error{"pose config: crop_size, crop_context and min_crop_side must be positive"};
  const int h = camera.height, w = camera.width;
  if (h < 1 || w < 1 || !(camera.fx > 0) || !(camera.fy > 0)) return Error{"part crops: camera size and focal lengths must be positive"};
  const Shape ms = b.shape(in.masks);
  const int64_t P = ms[0];
  if (!(b.shape(in.image) == Shape{h, w, 3}) || !(ms == Shape{P, h, w}) || !(b.shape(in.classes) == Shape{P}) ||
      !(b.shape(in.count) == Shape{1}))
    return Error{"part crops: image [" + std::to_string(h) + ", " + std::to_string(w) + ", 3], masks [P, " +
                 std::to_string(h) + ", " + std::to_string(w) + "], classes [P] and count [1] expected"};
  PartCrops out;
  out.crops = b.tensor("pose.crop", Shape{P, size, size, 3});
  out.geometry = b.tensor("pose.geometry", Shape{P, 4});
  out.boxes = b.tensor("pose.crop_box", Shape{P, 3});
  out.classes = b.tensor("pose.cls", Shape{P}, DType::kI32);
  out.source = b.tensor("pose.crop_source", Shape{P}, DType::kI32);
  out.count = b.tensor("pose.crop_count", Shape{1}, DType::kI32);
  const TensorId scratch = b.tensor("pose.crop.scratch", Shape{4 * int64_t{size} * size}, DType::kU8);
  const PartCrops o = out;
  const CameraIntrinsics cam = camera;
  b.step("pose.crop", {in.image, in.masks, in.classes, in.count},
         {o.crops, o.geometry, o.boxes, o.classes, o.source, o.count, scratch},
         [=](std::span<const Tensor> v) -> Status {
           const int32_t n = *at(v, in.count).as<const int32_t>();
           if (n < 0 || n > P) return Error{"mask count " + std::to_string(n) + " outside 0.." + std::to_string(P)};
           const uint8_t* rgb = at(v, in.image).as<const uint8_t>();
           int32_t made = 0;
           for (int32_t m = 0; m < n; ++m) {
             const uint8_t* mask = at(v, in.masks).as<const uint8_t>() + int64_t{m} * h * w;
             detect::CropBox box;
             if (!detect::mask_box(mask, h, w, context, &box, min_side)) continue;
             detect::crop_part(rgb, mask, h, w, box, size, gain, at(v, scratch).as<uint8_t>(),
                               at(v, o.crops).as<float>() + int64_t{made} * size * size * 3);
             const std::array<float, 4> g = detect::crop_geometry(box, cam.fx, cam.fy, cam.cx, cam.cy);
             for (int i = 0; i < 4; ++i) at(v, o.geometry).as<float>()[4 * made + i] = g[static_cast<size_t>(i)];
             float* bx = at(v, o.boxes).as<float>() + 3 * made;
             bx[0] = static_cast<float>(box.u);
             bx[1] = static_cast<float>(box.v);
             bx[2] = static_cast<float>(box.side);
             at(v, o.classes).as<int32_t>()[made] = at(v, in.classes).as<const int32_t>()[m];
             at(v, o.source).as<int32_t>()[made] = m;
             ++made;
           }
           *at(v, o.count).as<int32_t>() = made;
           return Status::Ok();
         });
  return out;
}

}  // namespace dfgap::engine::graph
