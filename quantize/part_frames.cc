#include "quantize/part_frames.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "dataset/view.h"

namespace dfgap::quantize {

Result<PartFrames> ground_truth_part_frames(const std::filesystem::path& split, int max_parts, size_t max_frames) {
  Result<std::vector<std::string>> names = list_views(split);
  if (!names) return names.error();
  PartFrames out;
  for (const std::string& name : *names) {
    if (out.frames.size() == max_frames) break;
    Result<View> view = read_view(split, name, {.rgb = true, .depth = false, .segmentation = true});
    if (!view) return view.error();
    const int h = view->rgb.rows, w = view->rgb.cols;
    const Eigen::Matrix3d& k = view->meta.camera.K;
    const engine::graph::CameraIntrinsics cam{w, h, k(0, 0), k(1, 1), k(0, 2), k(1, 2)};
    if (out.frames.empty()) {
      out.camera = cam;
    } else if (cam.width != out.camera.width || cam.height != out.camera.height || cam.fx != out.camera.fx ||
               cam.fy != out.camera.fy || cam.cx != out.camera.cx || cam.cy != out.camera.cy) {
      return Error{split.string() + ": view " + name + " has another camera than the first view's"};
    }
    PartFrame f;
    f.image.assign(view->rgb.data, view->rgb.data + size_t(h) * w * 3);
    const size_t pixels = size_t(h) * w;
    for (const PartAnnotation& part : view->parts) {
      if (f.parts() == max_parts) break;
      const size_t at = f.masks.size();
      f.masks.resize(at + pixels);
      size_t inside = 0;
      const int32_t* instance = view->instance.ptr<int32_t>();
      for (size_t i = 0; i < pixels; ++i) {
        const bool in = instance[i] == part.instance_id;
        f.masks[at + i] = in ? 255 : 0;
        inside += in;
      }
      if (inside == 0) {  // not visible in this view: golden.py skips it
        f.masks.resize(at);
        continue;
      }
      f.classes.push_back(static_cast<int32_t>(part.cls));
      const Eigen::Vector3d t = part.pose_in(view->meta.camera).t;
      f.t_camera.push_back({t.x(), t.y(), t.z()});
    }
    out.frames.push_back(std::move(f));
  }
  if (out.frames.empty()) return Error{split.string() + ": no view"};
  return out;
}

Result<PartFrame> segmented_part_frame(const FloatNetwork& seg, const RgbFrame& frame) {
  if (!seg.part_masks) return Error{"the segmentation network was built without part masks"};
  const engine::graph::PartMasks& pm = *seg.part_masks;
  const engine::Tensor& masks = seg.graph.tensor(pm.masks);
  if (masks.shape[1] != frame.height || masks.shape[2] != frame.width)
    return Error{"a calibration frame of " + std::to_string(frame.width) + "x" + std::to_string(frame.height) +
                 " is not the size the part masks are pasted at"};
  const std::vector<float> input = network_input(frame.rgb.data(), frame.width, frame.height, seg.image_size);
  const engine::Tensor& in = seg.graph.tensor(seg.image);
  std::memcpy(in.data, input.data(), input.size() * sizeof(float));
  if (Status s = seg.graph.run(); !s) return s.error();
  const int n = std::clamp(*seg.graph.tensor(pm.count).as<const int32_t>(), 0, static_cast<int32_t>(masks.shape[0]));
  const int32_t* row = seg.graph.tensor(pm.detection).as<const int32_t>();
  const int32_t* labels = seg.graph.tensor(seg.detections.labels).as<const int32_t>();
  const size_t pixels = size_t(frame.height) * frame.width;
  PartFrame f;
  f.image = frame.rgb;
  f.masks.assign(masks.as<const uint8_t>(), masks.as<const uint8_t>() + size_t(n) * pixels);
  for (int i = 0; i < n; ++i) f.classes.push_back(labels[row[i]] - 1);  // label 0 is the background
  return f;
}

Status feed_part_frame(const PoseNetwork& net, const PartFrame& frame) {
  const engine::Tensor& image = net.graph.tensor(net.inputs.image);
  const engine::Tensor& masks = net.graph.tensor(net.inputs.masks);
  if (frame.image.size() != image.bytes())
    return Error{"a calibration frame's image is not the pose network's camera size"};
  const int parts = std::min(frame.parts(), net.max_parts);
  const size_t pixels = static_cast<size_t>(masks.shape[1] * masks.shape[2]);
  if (frame.masks.size() != size_t(frame.parts()) * pixels) return Error{"a calibration frame's masks are not its parts'"};
  std::memcpy(image.data, frame.image.data(), frame.image.size());
  std::memcpy(masks.data, frame.masks.data(), size_t(parts) * pixels);
  int32_t* classes = net.graph.tensor(net.inputs.classes).as<int32_t>();
  std::fill(classes, classes + net.max_parts, 0);
  std::copy(frame.classes.begin(), frame.classes.begin() + parts, classes);
  *net.graph.tensor(net.inputs.count).as<int32_t>() = parts;
  return Status::Ok();
}

}  // namespace dfgap::quantize
