#include "dataset/synth/raster.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dfgap::synth {

void Rasterizer::draw(const std::vector<Eigen::Vector3f>& P, const std::vector<Eigen::Vector3i>& tris,
                      const Eigen::Matrix3d& K, int W, int H, float near_z) {
  buf_.width = W;
  buf_.height = H;
  buf_.depth.assign(static_cast<size_t>(W) * H, std::numeric_limits<float>::infinity());
  buf_.triangle.assign(static_cast<size_t>(W) * H, -1);
  screen_.assign(tris.size(), ScreenTriangle{});
  fx_ = static_cast<float>(K(0, 0));
  fy_ = static_cast<float>(K(1, 1));
  cx_ = static_cast<float>(K(0, 2));
  cy_ = static_cast<float>(K(1, 2));
  near_z_ = near_z;
  for (size_t t = 0; t < tris.size(); ++t) {
    ScreenTriangle& st = screen_[t];
    int behind = 0;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3f& p = P[tris[t][k]];
      if (p.z() < near_z) ++behind;
      st.inv_z[k] = 1.0f / p.z();
      st.s[k] = {fx_ * p.x() * st.inv_z[k] + cx_, fy_ * p.y() * st.inv_z[k] + cy_};
    }
    if (behind == 3) continue;
    if (behind > 0) {
      st.clipped = true;
      for (int k = 0; k < 3; ++k) st.cam[k] = P[tris[t][k]];
      draw_clipped(st.cam, static_cast<int32_t>(t));
      continue;
    }
    const Eigen::Vector2f e1 = st.s[1] - st.s[0], e2 = st.s[2] - st.s[0];
    const float area = e1.x() * e2.y() - e1.y() * e2.x();
    if (std::abs(area) < 1e-9f) continue;
    st.inv_area = 1.0f / area;
    fill(st.s, st.inv_z, static_cast<int32_t>(t));
  }
  for (size_t i = 0; i < buf_.depth.size(); ++i)
    if (buf_.triangle[i] < 0) buf_.depth[i] = 0.0f;
}

void Rasterizer::fill(const Eigen::Vector2f s[3], const float inv_z[3], int32_t id) {
  const int W = buf_.width, H = buf_.height;
  const Eigen::Vector2f e1 = s[1] - s[0], e2 = s[2] - s[0];
  const float area = e1.x() * e2.y() - e1.y() * e2.x();
  if (std::abs(area) < 1e-9f) return;
  const float inv_area = 1.0f / area;
  const float minx = std::min({s[0].x(), s[1].x(), s[2].x()});
  const float maxx = std::max({s[0].x(), s[1].x(), s[2].x()});
  const float miny = std::min({s[0].y(), s[1].y(), s[2].y()});
  const float maxy = std::max({s[0].y(), s[1].y(), s[2].y()});
  const int x0 = std::max(0, static_cast<int>(std::ceil(minx)));
  const int x1 = std::min(W - 1, static_cast<int>(std::floor(maxx)));
  const int y0 = std::max(0, static_cast<int>(std::ceil(miny)));
  const int y1 = std::min(H - 1, static_cast<int>(std::floor(maxy)));
  if (x0 > x1 || y0 > y1) return;
  // Edge function of edge (a -> b) at pixel p, oriented so inside is >= 0 for either winding.
  const float sign = area > 0 ? 1.0f : -1.0f;
  auto edge = [&](int a, int b, float px, float py) {
    return sign * ((s[b].x() - s[a].x()) * (py - s[a].y()) - (s[b].y() - s[a].y()) * (px - s[a].x()));
  };
  const float abs_inv_area = std::abs(inv_area);
  for (int y = y0; y <= y1; ++y) {
    const float py = static_cast<float>(y);
    float* drow = buf_.depth.data() + static_cast<size_t>(y) * W;
    int32_t* trow = buf_.triangle.data() + static_cast<size_t>(y) * W;
    for (int x = x0; x <= x1; ++x) {
      const float px = static_cast<float>(x);
      const float w0 = edge(1, 2, px, py), w1 = edge(2, 0, px, py), w2 = edge(0, 1, px, py);
      if (w0 < 0 || w1 < 0 || w2 < 0) continue;
      const float iz = (w0 * inv_z[0] + w1 * inv_z[1] + w2 * inv_z[2]) * abs_inv_area;
      const float z = 1.0f / iz;
      if (z < drow[x]) {
        drow[x] = z;
        trow[x] = id;
      }
    }
  }
}

// The part of a triangle in front of the near plane (a triangle or a quad), drawn as a fan: its
// pieces lie in the triangle's plane, so their interpolated depth is the triangle's.
void Rasterizer::draw_clipped(const Eigen::Vector3f p[3], int32_t id) {
  Eigen::Vector3f poly[4];
  int n = 0;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3f& a = p[k];
    const Eigen::Vector3f& b = p[(k + 1) % 3];
    const bool a_in = a.z() >= near_z_, b_in = b.z() >= near_z_;
    if (a_in) poly[n++] = a;
    if (a_in != b_in) poly[n++] = a + (b - a) * ((near_z_ - a.z()) / (b.z() - a.z()));
  }
  Eigen::Vector2f s[4];
  float inv_z[4];
  for (int k = 0; k < n; ++k) {
    inv_z[k] = 1.0f / poly[k].z();
    s[k] = {fx_ * poly[k].x() * inv_z[k] + cx_, fy_ * poly[k].y() * inv_z[k] + cy_};
  }
  for (int k = 1; k + 1 < n; ++k) {
    const Eigen::Vector2f ts[3] = {s[0], s[k], s[k + 1]};
    const float tz[3] = {inv_z[0], inv_z[k], inv_z[k + 1]};
    fill(ts, tz, id);
  }
}

Eigen::Vector3f Rasterizer::barycentric(int t, float u, float v) const {
  const ScreenTriangle& st = screen_[t];
  if (st.clipped) {
    // Where the pixel's ray meets the triangle's plane, in the triangle's own weights.
    const Eigen::Vector3f d((u - cx_) / fx_, (v - cy_) / fy_, 1.0f);
    const Eigen::Vector3f n = (st.cam[1] - st.cam[0]).cross(st.cam[2] - st.cam[0]);
    const Eigen::Vector3f x = d * (n.dot(st.cam[0]) / n.dot(d));
    const float a0 = (st.cam[1] - x).cross(st.cam[2] - x).dot(n);
    const float a1 = (st.cam[2] - x).cross(st.cam[0] - x).dot(n);
    const float a2 = (st.cam[0] - x).cross(st.cam[1] - x).dot(n);
    return Eigen::Vector3f(a0, a1, a2) / (a0 + a1 + a2);
  }
  auto edge = [&](int a, int b) {
    return (st.s[b].x() - st.s[a].x()) * (v - st.s[a].y()) - (st.s[b].y() - st.s[a].y()) * (u - st.s[a].x());
  };
  Eigen::Vector3f w(edge(1, 2) * st.inv_area * st.inv_z[0], edge(2, 0) * st.inv_area * st.inv_z[1],
                    edge(0, 1) * st.inv_area * st.inv_z[2]);
  return w / w.sum();
}

}  // namespace dfgap::synth
