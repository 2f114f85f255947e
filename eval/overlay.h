#pragma once
// Drawing part predictions or ground truth over an RGB image: class-coloured masks, the part frame
// as RGB axes, the 3D box and a "<class> <score>" label. Used by dfgap-viz and for reports.
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <opencv2/core.hpp>

#include "dataset/gapart.h"
#include "dataset/view.h"

namespace dfgap {

struct OverlayPart {
  PartClass cls = PartClass::kLineFixedHandle;
  float score = 1.0f;
  cv::Mat mask;  // CV_8U HxW, non-zero inside the part; empty: no mask (label at the origin)
  std::optional<PartPose> pose;          // part frame in the camera frame
  std::optional<Eigen::Vector3d> size;   // box extent S (the box spans [-S/2, S/2])
  std::string label;                     // empty: "<short class> <score>", e.g. "Sd.Dw 0.93"
};

struct OverlayStyle {
  float mask_alpha = 0.45f;     // weight of the class colour inside the mask
  bool contours = true;         // 1-px outline of each mask in its class colour
  bool axes = true;             // part frame: x red, y green, z blue
  bool boxes = true;            // the 12 edges of the 3D box (parts with a size)
  bool labels = true;
  double axis_fraction = 0.5;   // axis length = axis_fraction * max(size)
  double axis_length = 0.05;    // metres, for parts without a size
  int axis_thickness = 2;
  int box_thickness = 1;
  double font_scale = 0.4;
  double near_plane = 0.01;     // metres: geometry nearer than this (or behind) is clipped away
};

// The class palette (RGB), chosen to stay apart from each other and from the pure red, green and
// blue of the axes (mostly the Okabe-Ito colour-blind-safe set):
//   Ln.F.Hl orange (230,159,0)      Rd.F.Hl sky blue (86,180,233)   Sd.Bn green (0,158,115)
//   Hg.Dr yellow (240,228,66)       Sd.Dw blue (0,114,178)          Sd.Ld vermilion (213,94,0)
//   Hg.Ld pink (204,121,167)        Hg.Kb violet (148,103,189)      Hg.Hl brown (140,86,75)
cv::Vec3b part_class_color(PartClass c);

// Draws `parts` onto `rgb` (CV_8UC3, RGB order) in place: first every mask, then contours, boxes,
// axes and labels, so lines stay visible over other parts' masks. Geometry is projected with
// cam.K; segments are clipped at style.near_plane, so anything behind the camera draws nothing.
// An rgb that is not a non-empty CV_8UC3 is left untouched; a mask that is not CV_8U of rgb's
// size is ignored (as if absent), as are poses with non-finite entries.
void draw_overlay(cv::Mat& rgb, const CameraModel& cam, std::span<const OverlayPart> parts,
                  const OverlayStyle& style = {});

// Ground truth as overlay parts, one per annotated part in view order: mask = instance == id
// (empty when the view was read without segmentation), pose = part.pose_in(camera), size = S,
// score 1.
std::vector<OverlayPart> overlay_parts_from_view(const View& view);

}  // namespace dfgap
