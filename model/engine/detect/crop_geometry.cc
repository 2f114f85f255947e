#include "model/engine/detect/crop_geometry.h"

#include <cmath>

namespace dfgap::engine::detect {

std::array<float, 4> crop_geometry(const CropBox& box, double fx, double fy, double cx, double cy) {
  return {static_cast<float>((box.u - cx) / fx), static_cast<float>((box.v - cy) / fy),
          static_cast<float>(box.side / fx), static_cast<float>(box.side / fy)};
}

void crop_to_plane(const float* points, int n, const std::array<float, 4>& g, float* plane) {
  for (int i = 0; i < n; ++i) {
    plane[2 * i] = g[0] + (points[2 * i] - 0.5f) * g[2];
    plane[2 * i + 1] = g[1] + (points[2 * i + 1] - 0.5f) * g[3];
  }
}

std::array<float, 3> lift_translation(const float* trans, const std::array<float, 4>& g,
                                      float reference_depth) {
  const float z = reference_depth * std::exp(trans[2]);
  const float xn = g[0] + trans[0] * g[2];
  const float yn = g[1] + trans[1] * g[3];
  return {xn * z, yn * z, z};
}

}  // namespace dfgap::engine::detect
