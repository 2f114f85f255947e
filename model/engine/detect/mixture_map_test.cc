#include "model/engine/detect/mixture_map.h"

#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "model/engine/detect/test_fixture.h"

namespace dfgap::engine::detect {
namespace {

using testing::Fixture;

// MixtureProbabilityModel.forward's expressions after its branches (K = 32 on a 16 x 12 map),
// some mu arguments past the exp cap.
TEST(DetectMixtureMap, MatchesMixtureProbabilityModel) {
  Fixture fx("mixture");
  const int k = 32, h = 16, w = 12;
  std::vector<float> mu(2 * k), sigma(2 * k), rho(k);
  mixture_components(fx.f("raw_mu").data(), fx.f("raw_sigma2").data(), fx.f("raw_rho").data(), k, 0.95f,
                     mu.data(), sigma.data(), rho.data());
  testing::expect_near_all(mu, fx.f("mu"), 1e-6f, 0.0f, "mu");
  testing::expect_near_all(sigma, fx.f("sigma"), 1e-6f, 0.0f, "sigma");
  testing::expect_near_all(rho, fx.f("rho"), 1e-6f, 1e-7f, "rho");
  const std::vector<float> pi = testing::chw_to_hwc(fx.f("pi_logits"), k, h, w);
  std::vector<float> out(static_cast<size_t>(h * w * (k + 1)));
  mixture_density_map(fx.f("mu").data(), fx.f("sigma").data(), fx.f("rho").data(), k, pi.data(),
                      fx.f("bg_logit").data(), h, w, out.data());
  // relative 1e-4: exp(-z) turns the float32 rounding of a large z into a relative error
  testing::expect_near_all(out, testing::chw_to_hwc(fx.f("prob_map"), k + 1, h, w), 1e-4f, 1e-30f, "P");
}

// Rows computed in two ranges (as the graph's threads do) are the whole map's, bit for bit.
TEST(DetectMixtureMap, RowRangesMakeTheWholeMap) {
  Fixture fx("mixture");
  const int k = 32, h = 16, w = 12;
  const std::vector<float> pi = testing::chw_to_hwc(fx.f("pi_logits"), k, h, w);
  const size_t n = static_cast<size_t>(h * w * (k + 1));
  std::vector<float> whole(n), split(n, -1.0f);
  mixture_density_map(fx.f("mu").data(), fx.f("sigma").data(), fx.f("rho").data(), k, pi.data(),
                      fx.f("bg_logit").data(), h, w, whole.data());
  for (const auto& [begin, end] : {std::pair{0, 5}, std::pair{5, h}})
    mixture_density_rows(fx.f("mu").data(), fx.f("sigma").data(), fx.f("rho").data(), k, pi.data(),
                         fx.f("bg_logit").data(), h, w, begin, end, split.data());
  EXPECT_EQ(split, whole);
}

TEST(DetectMixtureMap, CoordinateGridIntoItsChannels) {
  Fixture fx("mixture");
  const int h = 16, w = 12, c = 5;
  std::vector<float> map(static_cast<size_t>(h * w * c), -1.0f);
  coordinate_grid(h, w, c, 3, map.data());
  const std::vector<float> grid = testing::chw_to_hwc(fx.f("grid"), 2, h, w);
  for (size_t p = 0; p < static_cast<size_t>(h * w); ++p) {
    EXPECT_EQ(map[p * c + 3], grid[p * 2]);
    EXPECT_EQ(map[p * c + 4], grid[p * 2 + 1]);
    EXPECT_EQ(map[p * c + 2], -1.0f);  // other channels untouched
  }
}

}  // namespace
}  // namespace dfgap::engine::detect
