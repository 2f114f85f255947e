#pragma once
// A z-buffer rasterizer writing a visibility buffer: for each pixel the nearest triangle and its
// depth. Shading then runs once per visible pixel (deferred), and the same buffer gives exact
// instance masks and depth with no anti-aliasing blur between parts.
#include <cstdint>
#include <vector>

#include <Eigen/Dense>

namespace dfgap::synth {

struct VisibilityBuffer {
  int width = 0;
  int height = 0;
  std::vector<float> depth;       // z in the camera frame (metres); 0 where nothing was hit
  std::vector<int32_t> triangle;  // index into the triangle list; -1 where nothing was hit
};

// Perspective-correct barycentric weights of a pixel inside a projected triangle.
struct ScreenTriangle {
  Eigen::Vector2f s[3];
  float inv_z[3];
  float inv_area;
};

class Rasterizer {
 public:
  // Pixel centres are at integer coordinates (OpenCV's convention); triangles with a vertex
  // nearer than near_z are dropped (the camera is always metres away from the object).
  void draw(const std::vector<Eigen::Vector3f>& cam_positions, const std::vector<Eigen::Vector3i>& triangles,
            const Eigen::Matrix3d& K, int width, int height, float near_z = 0.05f);
  const VisibilityBuffer& buffer() const { return buf_; }
  Eigen::Vector3f barycentric(int triangle, float u, float v) const;

 private:
  VisibilityBuffer buf_;
  std::vector<ScreenTriangle> screen_;
};

}  // namespace dfgap::synth
