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

// Perspective-correct barycentric weights of a pixel inside a projected triangle. A triangle
// crossing the near plane is drawn clipped; its weights then come from the camera-space vertices.
struct ScreenTriangle {
  Eigen::Vector2f s[3];
  float inv_z[3];
  float inv_area;
  bool clipped = false;
  Eigen::Vector3f cam[3];
};

class Rasterizer {
 public:
  // Pixel centres are at integer coordinates (OpenCV's convention); triangles are clipped at
  // near_z (a wrist camera is centimetres from parts of a large object).
  void draw(const std::vector<Eigen::Vector3f>& cam_positions, const std::vector<Eigen::Vector3i>& triangles,
            const Eigen::Matrix3d& K, int width, int height, float near_z = 0.05f);
  const VisibilityBuffer& buffer() const { return buf_; }
  Eigen::Vector3f barycentric(int triangle, float u, float v) const;

 private:
  // Writes triangle `id` into the buffer where the screen triangle (s, inv_z) is nearest.
  void fill(const Eigen::Vector2f s[3], const float inv_z[3], int32_t id);
  void draw_clipped(const Eigen::Vector3f p[3], int32_t id);

  VisibilityBuffer buf_;
  std::vector<ScreenTriangle> screen_;
  float fx_ = 1, fy_ = 1, cx_ = 0, cy_ = 0, near_z_ = 0.05f;
};

}  // namespace dfgap::synth
