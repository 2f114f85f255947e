#include "dataset/synth/raster.h"

#include <gtest/gtest.h>

namespace dfgap::synth {
namespace {

Eigen::Matrix3d K10() {
  Eigen::Matrix3d K;
  K << 10, 0, 5, 0, 10, 5, 0, 0, 1;
  return K;
}

TEST(Rasterizer, CoversPixelsInsideAndLeavesTheRest) {
  // A square at z = 2 spanning x, y in [-0.2, 0.2] projects to pixels [4, 6] in both axes.
  std::vector<Eigen::Vector3f> p = {{-0.2f, -0.2f, 2}, {0.2f, -0.2f, 2}, {0.2f, 0.2f, 2}, {-0.2f, 0.2f, 2}};
  std::vector<Eigen::Vector3i> t = {{0, 1, 2}, {0, 3, 2}};  // both windings
  Rasterizer r;
  r.draw(p, t, K10(), 11, 11);
  const auto& b = r.buffer();
  int covered = 0;
  for (int y = 0; y < 11; ++y)
    for (int x = 0; x < 11; ++x) {
      const bool inside = x >= 4 && x <= 6 && y >= 4 && y <= 6;
      const size_t i = static_cast<size_t>(y) * 11 + x;
      EXPECT_EQ(b.triangle[i] >= 0, inside) << x << "," << y;
      if (inside) {
        EXPECT_FLOAT_EQ(b.depth[i], 2.0f);
        ++covered;
      } else {
        EXPECT_EQ(b.depth[i], 0.0f);
      }
    }
  EXPECT_EQ(covered, 9);
}

TEST(Rasterizer, NearerTriangleWinsAndDepthIsPerspectiveCorrect) {
  // A slanted plane z = 2 + x (camera frame) behind a small fronto-parallel triangle at z = 1.
  std::vector<Eigen::Vector3f> p = {{-1, -1, 1}, {1, -1, 3}, {1, 1, 3}, {-1, 1, 1},
                                    {-0.05f, -0.05f, 1}, {0.05f, -0.05f, 1}, {0, 0.05f, 1}};
  std::vector<Eigen::Vector3i> t = {{0, 1, 2}, {0, 2, 3}, {4, 5, 6}};
  Rasterizer r;
  r.draw(p, t, K10(), 11, 11);
  const auto& b = r.buffer();
  EXPECT_EQ(b.triangle[5 * 11 + 5], 2);
  EXPECT_FLOAT_EQ(b.depth[5 * 11 + 5], 1.0f);
  // Pixel (8, 5): ray x/z = 0.3 meets z = 2 + x at z = 2 / 0.7.
  EXPECT_NEAR(b.depth[5 * 11 + 8], 2.0 / 0.7, 1e-5);
  const Eigen::Vector3f w = r.barycentric(b.triangle[5 * 11 + 8], 8, 5);
  EXPECT_NEAR(w.sum(), 1.0f, 1e-6);
}

TEST(Rasterizer, DropsTrianglesBehindTheCamera) {
  std::vector<Eigen::Vector3f> p = {{-1, -1, -1}, {1, -1, -2}, {0, 1, -0.5f}};
  std::vector<Eigen::Vector3i> t = {{0, 1, 2}};
  Rasterizer r;
  r.draw(p, t, K10(), 11, 11);
  for (int32_t id : r.buffer().triangle) EXPECT_EQ(id, -1);
}

// A floor passing under and behind a close camera (the wrist camera's case): its triangles cross
// the near plane, and the part in front is drawn with the floor's depth and weights.
TEST(Rasterizer, ClipsTrianglesCrossingTheNearPlane) {
  // The plane y = 0.5 for z in [-1, 5]: the ray through pixel row v meets it at z = 5 / (v - 5).
  std::vector<Eigen::Vector3f> p = {{-2, 0.5f, -1}, {2, 0.5f, -1}, {2, 0.5f, 5}, {-2, 0.5f, 5}};
  std::vector<Eigen::Vector3i> t = {{0, 1, 2}, {0, 2, 3}};
  Rasterizer r;
  r.draw(p, t, K10(), 11, 11);
  const auto& b = r.buffer();
  for (int v : {7, 8, 10}) {
    const size_t i = static_cast<size_t>(v) * 11 + 5;
    ASSERT_GE(b.triangle[i], 0) << "row " << v;
    EXPECT_NEAR(b.depth[i], 5.0 / (v - 5), 1e-4) << "row " << v;
    const Eigen::Vector3f w = r.barycentric(b.triangle[i], 5, static_cast<float>(v));
    EXPECT_NEAR(w.sum(), 1.0f, 1e-5);
    EXPECT_GE(w.minCoeff(), -1e-5f);
    // The weights give back the point the ray hits.
    const Eigen::Vector3i& tri = t[static_cast<size_t>(b.triangle[i])];
    const Eigen::Vector3f x = w[0] * p[tri[0]] + w[1] * p[tri[1]] + w[2] * p[tri[2]];
    EXPECT_NEAR(x.z(), 5.0 / (v - 5), 1e-4);
    EXPECT_NEAR(x.y(), 0.5, 1e-5);
  }
  for (int v = 0; v <= 5; ++v) EXPECT_EQ(b.triangle[static_cast<size_t>(v) * 11 + 5], -1) << "row " << v;
}

}  // namespace
}  // namespace dfgap::synth
