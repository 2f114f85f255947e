#include "model/engine/detect/gram_schmidt.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "model/engine/detect/test_fixture.h"

namespace dfgap::engine::detect {
namespace {

using testing::Fixture;

// rotation.gram_schmidt on 40 axis pairs, a zero y axis and a zero x axis among them.
TEST(DetectGramSchmidt, MatchesRotationPy) {
  Fixture fx("gram_schmidt");
  const std::vector<float> a1 = fx.f("a1"), a2 = fx.f("a2");
  std::vector<float> r(40 * 9);
  for (size_t i = 0; i < 40; ++i) gram_schmidt(&a1[3 * i], &a2[3 * i], &r[9 * i]);
  testing::expect_near_all(r, fx.f("R"), 1e-5f, 1e-5f, "R");
}

TEST(DetectGramSchmidt, GivesARotation) {
  const float a1[3] = {0.3f, -2.0f, 0.7f}, a2[3] = {1.0f, 0.4f, -0.2f};
  float r[9];
  gram_schmidt(a1, a2, r);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      float dot = 0;
      for (int k = 0; k < 3; ++k) dot += r[3 * k + i] * r[3 * k + j];
      EXPECT_NEAR(dot, i == j ? 1.0f : 0.0f, 1e-6f);
    }
  const float det = r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) +
                    r[2] * (r[3] * r[7] - r[4] * r[6]);
  EXPECT_NEAR(det, 1.0f, 1e-6f);
}

}  // namespace
}  // namespace dfgap::engine::detect
