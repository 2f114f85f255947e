#include "model/engine/ops/test_util.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>

namespace dfgap::engine::ops::testing {

::testing::AssertionResult all_close(const std::vector<float>& got, const std::vector<float>& want,
                                     double rel, double abs) {
  if (got.size() != want.size())
    return ::testing::AssertionFailure() << "size " << got.size() << " vs " << want.size();
  size_t worst = 0;
  double worst_excess = -1.0;
  for (size_t i = 0; i < got.size(); ++i) {
    const double err = std::fabs(double{got[i]} - double{want[i]});
    const double excess = err - (abs + rel * std::fabs(double{want[i]}));
    if (!(excess <= 0.0) || std::isnan(got[i]) != std::isnan(want[i])) {
      if (!(excess <= worst_excess)) worst_excess = std::isnan(excess) ? 1e30 : excess, worst = i;
    }
  }
  if (worst_excess < 0.0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "element " << worst << " of " << got.size() << ": got "
                                       << got[worst] << ", want " << want[worst] << " (rel " << rel
                                       << ", abs " << abs << ")";
}

::testing::AssertionResult within_lsb(const std::vector<int8_t>& got, const std::vector<int8_t>& want,
                                      int lsb) {
  if (got.size() != want.size())
    return ::testing::AssertionFailure() << "size " << got.size() << " vs " << want.size();
  for (size_t i = 0; i < got.size(); ++i)
    if (std::abs(int{got[i]} - int{want[i]}) > lsb)
      return ::testing::AssertionFailure() << "element " << i << ": got " << int{got[i]} << ", want "
                                           << int{want[i]} << " (> " << lsb << " LSB)";
  return ::testing::AssertionSuccess();
}

QuantizedProblem::QuantizedProblem(const Shape& in, const Shape& weights, const Shape& out, int64_t taps,
                                   std::mt19937& rng)
    : x(in), w(weights), y(out, int8_t{-99}), bias(Shape{weights[0]}) {
  fill_uniform(x, rng, -128, 127);
  fill_uniform(w, rng, -127, 127);
  fill_uniform(bias, rng, -5000, 5000);
  std::uniform_real_distribution<float> scale(0.002f, 0.02f);
  for (int64_t c = 0; c < weights[0]; ++c) weight_scales.push_back(scale(rng));
  x.t.quant = {0.05f, 7, nullptr, 0};
  w.t.quant = {1.0f, 0, weight_scales.data(), 0};
  y.t.quant = {0.05f * 0.01f * 40.0f * std::sqrt(static_cast<float>(taps)), -3, nullptr, 0};
}

const TorchFixtures& TorchFixtures::get() {
  static const TorchFixtures f = [] {
    TorchFixtures t;
    const char* root = std::getenv("DFGAP_SOURCE_DIR");
    const std::filesystem::path path =
        std::filesystem::path(root ? root : ".") / "tests/fixtures/engine/ops_torch.npz";
    auto r = read_npz(path);
    if (r) t.arrays_ = std::move(*r);
    else t.error_ = r.error().message;
    return t;
  }();
  return f;
}

Owned<float> TorchFixtures::tensor(const std::string& key) const {
  auto it = arrays_.find(key);
  if (it == arrays_.end() || it->second.descr != "<f4") {
    ADD_FAILURE() << "fixture " << key << " missing or not float32 " << error_;
    return Owned<float>(Shape{1});
  }
  Shape s;
  s.rank = static_cast<int>(it->second.shape.size());
  for (int i = 0; i < s.rank; ++i) s[i] = it->second.shape[static_cast<size_t>(i)];
  Owned<float> o(s);
  std::memcpy(o.p(), it->second.data.data(), o.data.size() * sizeof(float));
  return o;
}

}  // namespace dfgap::engine::ops::testing
