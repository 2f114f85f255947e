#include "eval/overlay.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cmath>
#include <cstdio>
#include <utility>

#include <opencv2/imgproc.hpp>

namespace dfgap {
namespace {

constexpr std::array<std::array<uint8_t, 3>, kNumPartClasses> kPalette = {{
    {230, 159, 0},    // line_fixed_handle: orange
    {86, 180, 233},   // round_fixed_handle: sky blue
    {0, 158, 115},    // slider_button: bluish green
    {240, 228, 66},   // hinge_door: yellow
    {0, 114, 178},    // slider_drawer: blue
    {213, 94, 0},     // slider_lid: vermilion
    {204, 121, 167},  // hinge_lid: reddish purple
    {148, 103, 189},  // hinge_knob: violet
    {140, 86, 75},    // hinge_handle: brown
}};

// Lines are drawn with 4 fractional bits so sub-pixel endpoints land where they project.
constexpr int kShift = 4;
constexpr double kScale = 1 << kShift;

cv::Scalar scalar_of(const cv::Vec3b& c) { return cv::Scalar(c[0], c[1], c[2]); }

bool valid_mask(const cv::Mat& mask, const cv::Mat& rgb) {
  return !mask.empty() && mask.type() == CV_8UC1 && mask.size() == rgb.size();
}

bool finite_pose(const PartPose& p) { return p.R.allFinite() && p.t.allFinite(); }

// Keeps the part of segment a-b with z >= zn; false when none is left.
bool clip_near(Eigen::Vector3d& a, Eigen::Vector3d& b, double zn) {
  const bool in_a = a.z() >= zn, in_b = b.z() >= zn;
  if (!in_a && !in_b) return false;
  if (in_a && in_b) return true;
  const Eigen::Vector3d p = a + (zn - a.z()) / (b.z() - a.z()) * (b - a);
  (in_a ? b : a) = p;
  return true;
}

// Liang-Barsky: keeps the part of segment p-q inside [lo, hi]; false when none is left. Done in
// doubles so points projected from near the camera plane never overflow the int drawing API.
bool clip_rect(Eigen::Vector2d& p, Eigen::Vector2d& q, const Eigen::Vector2d& lo,
               const Eigen::Vector2d& hi) {
  const Eigen::Vector2d d = q - p;
  double t0 = 0, t1 = 1;
  for (int axis = 0; axis < 2; ++axis) {
    const std::array<std::pair<double, double>, 2> pq = {
        {{-d[axis], p[axis] - lo[axis]}, {d[axis], hi[axis] - p[axis]}}};
    for (const auto& [den, num] : pq) {
      if (den == 0) {
        if (num < 0) return false;
        continue;
      }
      const double t = num / den;
      if (den < 0) t0 = std::max(t0, t);
      else t1 = std::min(t1, t);
      if (t0 > t1) return false;
    }
  }
  const Eigen::Vector2d p0 = p;
  p = p0 + t0 * d;
  q = p0 + t1 * d;
  return true;
}

cv::Point fixed_point(const Eigen::Vector2d& v) {
  return {static_cast<int>(std::lround(v.x() * kScale)), static_cast<int>(std::lround(v.y() * kScale))};
}

// A camera-frame segment, clipped at the near plane and to the image (plus a margin so thick
// lines leaving the image keep their ends off-screen).
void draw_segment(cv::Mat& rgb, const CameraModel& cam, Eigen::Vector3d a, Eigen::Vector3d b,
                  const cv::Scalar& color, int thickness, double near_plane) {
  if (!clip_near(a, b, near_plane)) return;
  Eigen::Vector2d pa = cam.project(a), pb = cam.project(b);
  if (!pa.allFinite() || !pb.allFinite()) return;
  const double margin = thickness + 2.0;
  if (!clip_rect(pa, pb, {-margin, -margin}, {rgb.cols - 1 + margin, rgb.rows - 1 + margin})) return;
  cv::line(rgb, fixed_point(pa), fixed_point(pb), color, thickness, cv::LINE_8, kShift);
}

struct MaskBox {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  bool empty() const { return x1 < x0; }
};

// Alpha-blends the colour into the masked pixels (integer weights out of 256) and returns the
// bounding box of those pixels.
MaskBox blend_mask(cv::Mat& rgb, const cv::Mat& mask, const cv::Vec3b& color, float alpha) {
  const int a = std::clamp(static_cast<int>(std::lround(alpha * 256.0f)), 0, 256);
  const std::array<int, 3> ca = {color[0] * a, color[1] * a, color[2] * a};
  MaskBox box{rgb.cols, rgb.rows, -1, -1};
  for (int y = 0; y < rgb.rows; ++y) {
    const uint8_t* m = mask.ptr<uint8_t>(y);
    cv::Vec3b* px = rgb.ptr<cv::Vec3b>(y);
    bool any = false;
    for (int x = 0; x < rgb.cols; ++x) {
      if (!m[x]) continue;
      for (int c = 0; c < 3; ++c)
        px[x][c] = static_cast<uint8_t>((px[x][c] * (256 - a) + ca[c] + 128) >> 8);
      box.x0 = std::min(box.x0, x);
      box.x1 = std::max(box.x1, x);
      any = true;
    }
    if (any) {
      box.y0 = std::min(box.y0, y);
      box.y1 = y;
    }
  }
  if (box.y1 < 0) return MaskBox{};
  return box;
}

std::string default_label(const OverlayPart& p) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%s %.2f", std::string(part_class_short(p.cls)).c_str(),
                static_cast<double>(p.score));
  return buf;
}

// A filled tag in the class colour with black or white text, whichever reads better, anchored
// with its bottom-left corner at `anchor` when that fits, else moved inside the image.
void draw_label(cv::Mat& rgb, const std::string& text, cv::Point anchor, const cv::Vec3b& color,
                double font_scale) {
  constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
  constexpr int kPad = 2;
  int baseline = 0;
  const cv::Size ts = cv::getTextSize(text, kFont, font_scale, 1, &baseline);
  const int w = ts.width + 2 * kPad, h = ts.height + baseline + 2 * kPad;
  int x = std::clamp(anchor.x, 0, std::max(0, rgb.cols - w));
  int y = anchor.y - h;  // top of the tag
  if (y < 0) y = std::min(anchor.y + 1, std::max(0, rgb.rows - h));
  cv::rectangle(rgb, cv::Rect(x, y, w, h), scalar_of(color), cv::FILLED);
  const double luma = 0.299 * color[0] + 0.587 * color[1] + 0.114 * color[2];
  const cv::Scalar ink = luma > 140 ? cv::Scalar(0, 0, 0) : cv::Scalar(255, 255, 255);
  cv::putText(rgb, text, {x + kPad, y + kPad + ts.height}, kFont, font_scale, ink, 1, cv::LINE_AA);
}

constexpr std::array<std::pair<int, int>, 12> kBoxEdges = {{
    {0, 1}, {1, 2}, {2, 3}, {3, 0},  // +z face
    {4, 5}, {5, 6}, {6, 7}, {7, 4},  // -z face
    {0, 4}, {1, 5}, {2, 6}, {3, 7},
}};

}  // namespace

cv::Vec3b part_class_color(PartClass c) {
  const int i = static_cast<int>(c);
  if (i < 0 || i >= kNumPartClasses) return {255, 255, 255};
  return {kPalette[i][0], kPalette[i][1], kPalette[i][2]};
}

void draw_overlay(cv::Mat& rgb, const CameraModel& cam, std::span<const OverlayPart> parts,
                  const OverlayStyle& style) {
  if (rgb.empty() || rgb.type() != CV_8UC3) return;
  std::vector<MaskBox> mask_boxes(parts.size());
  for (size_t i = 0; i < parts.size(); ++i)
    if (valid_mask(parts[i].mask, rgb))
      mask_boxes[i] = blend_mask(rgb, parts[i].mask, part_class_color(parts[i].cls), style.mask_alpha);

  if (style.contours) {
    std::vector<std::vector<cv::Point>> contours;
    for (size_t i = 0; i < parts.size(); ++i) {
      if (mask_boxes[i].empty()) continue;
      contours.clear();
      cv::findContours(parts[i].mask, contours, cv::RETR_LIST, cv::CHAIN_APPROX_SIMPLE);
      cv::drawContours(rgb, contours, -1, scalar_of(part_class_color(parts[i].cls)), 1, cv::LINE_8);
    }
  }

  if (style.boxes) {
    for (const auto& p : parts) {
      if (!p.pose || !p.size || !finite_pose(*p.pose) || !p.size->allFinite()) continue;
      std::array<Eigen::Vector3d, 8> c = canonical_corners(*p.size);
      for (auto& v : c) v = p.pose->R * v + p.pose->t;
      const cv::Scalar color = scalar_of(part_class_color(p.cls));
      for (const auto& [a, b] : kBoxEdges)
        draw_segment(rgb, cam, c[a], c[b], color, style.box_thickness, style.near_plane);
    }
  }

  if (style.axes) {
    const std::array<cv::Scalar, 3> axis_color = {cv::Scalar(255, 0, 0), cv::Scalar(0, 255, 0),
                                                  cv::Scalar(0, 0, 255)};
    for (const auto& p : parts) {
      if (!p.pose || !finite_pose(*p.pose)) continue;
      double len = style.axis_length;
      if (p.size && p.size->allFinite() && p.size->maxCoeff() > 0)
        len = style.axis_fraction * p.size->maxCoeff();
      // z last: it often points along the view ray, where it is a dot on top of the others.
      for (int k = 0; k < 3; ++k)
        draw_segment(rgb, cam, p.pose->t, p.pose->t + len * p.pose->R.col(k), axis_color[k],
                     style.axis_thickness, style.near_plane);
    }
  }

  if (style.labels) {
    for (size_t i = 0; i < parts.size(); ++i) {
      const OverlayPart& p = parts[i];
      cv::Point anchor;
      if (!mask_boxes[i].empty()) {
        anchor = {mask_boxes[i].x0, mask_boxes[i].y0};
      } else if (p.pose && finite_pose(*p.pose) && p.pose->t.z() >= style.near_plane) {
        const Eigen::Vector2d uv = cam.project(p.pose->t);
        if (!(uv.x() >= 0 && uv.y() >= 0 && uv.x() < rgb.cols && uv.y() < rgb.rows)) continue;
        anchor = {static_cast<int>(uv.x()) + 3, static_cast<int>(uv.y()) - 3};
      } else {
        continue;
      }
      draw_label(rgb, p.label.empty() ? default_label(p) : p.label, anchor,
                 part_class_color(p.cls), style.font_scale);
    }
  }
}

std::vector<OverlayPart> overlay_parts_from_view(const View& view) {
  std::vector<OverlayPart> out;
  out.reserve(view.parts.size());
  const bool have_instance = !view.instance.empty() && view.instance.type() == CV_32SC1;
  for (const auto& part : view.parts) {
    OverlayPart o;
    o.cls = part.cls;
    o.score = 1.0f;
    if (have_instance) {
      cv::compare(view.instance, cv::Scalar(part.instance_id), o.mask, cv::CMP_EQ);  // 0 / 255
      o.mask &= cv::Scalar(1);
    }
    o.pose = part.pose_in(view.meta.camera);
    o.size = part.S;
    out.push_back(std::move(o));
  }
  return out;
}

}  // namespace dfgap
