#include "app/edge/status_render.h"

#include <algorithm>
#include <cstdio>

#include <opencv2/imgproc.hpp>

#include "eval/overlay.h"

namespace dfgap::edge {

Result<FrameRenderer> FrameRenderer::create(std::optional<std::array<double, 4>> intrinsics, int min_width) {
  auto encoder = JpegEncoder::create(85);
  if (!encoder) return encoder.error();
  return FrameRenderer(std::move(*encoder), intrinsics, min_width);
}

int FrameRenderer::scale_for(int width) const { return width > 0 ? std::max(1, min_width_ / width) : 1; }

Status FrameRenderer::render(const FrameResult& r, std::vector<uint8_t>& jpeg) {
  if (r.width <= 0 || r.height <= 0 || r.rgb.size() < size_t(r.width) * size_t(r.height) * 3)
    return Error{"status page: the frame has no image"};
  const int s = scale_for(r.width);
  // const_cast: the source image and masks are only read (resized into new Mats).
  const cv::Mat source(r.height, r.width, CV_8UC3, const_cast<uint8_t*>(r.rgb.data()));
  cv::Mat rgb;
  cv::resize(source, rgb, cv::Size(r.width * s, r.height * s), 0, 0, cv::INTER_NEAREST);
  CameraModel cam;
  cam.width = rgb.cols;
  cam.height = rgb.rows;
  if (intrinsics_) {
    const auto& k = *intrinsics_;
    // Pixel centres stay on pixel centres: u' + 0.5 = s (u + 0.5).
    cam.K << k[0] * s, 0, (k[2] + 0.5) * s - 0.5, 0, k[1] * s, (k[3] + 0.5) * s - 0.5, 0, 0, 1;
  }
  std::vector<OverlayPart> parts;
  for (int i = 0; i < r.count; ++i) {
    const PartResult& p = r.parts[size_t(i)];
    OverlayPart o;
    o.cls = static_cast<PartClass>(std::clamp(p.part_class, 0, kNumPartClasses - 1));
    o.score = p.score;
    cv::resize(cv::Mat(r.height, r.width, CV_8U, const_cast<uint8_t*>(r.mask(i))), o.mask, rgb.size(), 0, 0,
               cv::INTER_NEAREST);
    char label[96];
    if (p.has_pose) {
      std::snprintf(label, sizeof label, "%d %s %.2f +-%.0fdeg", i + 1, std::string(part_class_short(o.cls)).c_str(),
                    double(p.score), double(p.sigma_rotation_deg));
      if (intrinsics_) {
        PartPose pose;
        for (int row = 0; row < 3; ++row)
          for (int col = 0; col < 3; ++col) pose.R(row, col) = p.rotation[size_t(3 * row + col)];
        pose.t = Eigen::Vector3d(p.translation[0], p.translation[1], p.translation[2]);
        o.pose = pose;
      }
    } else {
      std::snprintf(label, sizeof label, "%d %s %.2f", i + 1, std::string(part_class_short(o.cls)).c_str(),
                    double(p.score));
    }
    o.label = label;
    parts.push_back(std::move(o));
  }
  OverlayStyle style;
  style.font_scale = 0.45;
  draw_overlay(rgb, cam, parts, style);
  return encoder_.encode(std::span<const uint8_t>(rgb.data, rgb.total() * 3), rgb.cols, rgb.rows, jpeg);
}

}  // namespace dfgap::edge
