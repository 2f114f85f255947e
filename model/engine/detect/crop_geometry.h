#pragma once
// A part crop's place on the normalised camera plane (crop.py): the geometry vector the pose
// net gets, and the two maps through it, keypoints to the plane and the predicted translation
// to metres.
#include <array>

namespace dfgap::engine::detect {

// A square crop: centre (u, v) and side in pixels of the full image, in double as crop.py's
// Python floats are.
struct CropBox {
  double u = 0, v = 0, side = 0;
};

// CropBox.geometry: g = ((u - cx) / fx, (v - cy) / fy, side / fx, side / fy), float32.
std::array<float, 4> crop_geometry(const CropBox& box, double fx, double fy, double cx, double cy);

// crop_to_plane: crop-normalised points (n, 2) to (g0 + (c_x - 0.5) g2, g1 + (c_y - 0.5) g3).
void crop_to_plane(const float* points, int n, const std::array<float, 4>& g, float* plane);

// lift_translation: (du, dv, dz) to t = z (g0 + du g2, g1 + dv g3, 1), z = reference e^dz.
std::array<float, 3> lift_translation(const float* trans, const std::array<float, 4>& g,
                                      float reference_depth);

}  // namespace dfgap::engine::detect
