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
  const float fx = static_cast<float>(K(0, 0)), fy = static_cast<float>(K(1, 1));
  const float cx = static_cast<float>(K(0, 2)), cy = static_cast<float>(K(1, 2));
  for (size_t t = 0; t < tris.size(); ++t) {
    ScreenTriangle& st = screen_[t];
    bool behind = false;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3f& p = P[tris[t][k]];
      if (p.z() < near_z) behind = true;
      st.inv_z[k] = 1.0f / p.z();
      st.s[k] = {fx * p.x() * st.inv_z[k] + cx, fy * p.y() * st.inv_z[k] + cy};
    }
    if (behind) continue;
    const Eigen::Vector2f e1 = st.s[1] - st.s[0], e2 = st.s[2] - st.s[0];
    const float area = e1.x() * e2.y() - e1.y() * e2.x();
    if (std::abs(area) < 1e-9f) continue;
    st.inv_area = 1.0f / area;
    const float minx = std::min({st.s[0].x(), st.s[1].x(), st.s[2].x()});
    const float maxx = std::max({st.s[0].x(), st.s[1].x(), st.s[2].x()});
    const float miny = std::min({st.s[0].y(), st.s[1].y(), st.s[2].y()});
    const float maxy = std::max({st.s[0].y(), st.s[1].y(), st.s[2].y()});
    const int x0 = std::max(0, static_cast<int>(std::ceil(minx)));
    const int x1 = std::min(W - 1, static_cast<int>(std::floor(maxx)));
    const int y0 = std::max(0, static_cast<int>(std::ceil(miny)));
    const int y1 = std::min(H - 1, static_cast<int>(std::floor(maxy)));
    if (x0 > x1 || y0 > y1) continue;
    // Edge function of edge (a -> b) at pixel p, oriented so inside is >= 0 for either winding.
    const float sign = area > 0 ? 1.0f : -1.0f;
    auto edge = [&](int a, int b, float px, float py) {
      return sign * ((st.s[b].x() - st.s[a].x()) * (py - st.s[a].y()) -
                     (st.s[b].y() - st.s[a].y()) * (px - st.s[a].x()));
    };
    const float abs_inv_area = std::abs(st.inv_area);
    for (int y = y0; y <= y1; ++y) {
      const float py = static_cast<float>(y);
      float* drow = buf_.depth.data() + static_cast<size_t>(y) * W;
      int32_t* trow = buf_.triangle.data() + static_cast<size_t>(y) * W;
      for (int x = x0; x <= x1; ++x) {
        const float px = static_cast<float>(x);
        const float w0 = edge(1, 2, px, py), w1 = edge(2, 0, px, py), w2 = edge(0, 1, px, py);
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const float inv_z = (w0 * st.inv_z[0] + w1 * st.inv_z[1] + w2 * st.inv_z[2]) * abs_inv_area;
        const float z = 1.0f / inv_z;
        if (z < drow[x]) {
          drow[x] = z;
          trow[x] = static_cast<int32_t>(t);
        }
      }
    }
  }
  for (size_t i = 0; i < buf_.depth.size(); ++i)
    if (buf_.triangle[i] < 0) buf_.depth[i] = 0.0f;
}

Eigen::Vector3f Rasterizer::barycentric(int t, float u, float v) const {
  const ScreenTriangle& st = screen_[t];
  auto edge = [&](int a, int b) {
    return (st.s[b].x() - st.s[a].x()) * (v - st.s[a].y()) - (st.s[b].y() - st.s[a].y()) * (u - st.s[a].x());
  };
  Eigen::Vector3f w(edge(1, 2) * st.inv_area * st.inv_z[0], edge(2, 0) * st.inv_area * st.inv_z[1],
                    edge(0, 1) * st.inv_area * st.inv_z[2]);
  return w / w.sum();
}

}  // namespace dfgap::synth
