#pragma once
// Test-only: the detect kernels' fixtures (tests/fixtures/engine/detect/NAME.npz from
// make_fixtures.py) read as float arrays, and the NCHW -> NHWC conversion of feature maps.
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <cmath>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "dataset/npz.h"
#include "model/engine/detect/box.h"

namespace dfgap::engine::detect::testing {

class Fixture {
 public:
  explicit Fixture(const std::string& name) {
    const char* root = std::getenv("DFGAP_SOURCE_DIR");
    const std::filesystem::path dir = std::filesystem::path(root ? root : ".") / "tests" /
                                      "fixtures" / "engine" / "detect";
    auto r = read_npz(dir / (name + ".npz"));
    if (!r.ok()) {
      ADD_FAILURE() << r.error().message;
      return;
    }
    arrays_ = std::move(r.value());
  }

  std::vector<int64_t> shape(const std::string& key) const { return get(key).shape; }

  // float32 arrays as floats, uint8 ones widened.
  std::vector<float> f(const std::string& key) const {
    const NpyArray& a = get(key);
    std::vector<float> out(static_cast<size_t>(a.element_count()));
    if (a.descr == "<f4") {
      std::memcpy(out.data(), a.data.data(), out.size() * sizeof(float));
    } else if (a.descr == "|u1") {
      for (size_t i = 0; i < out.size(); ++i) out[i] = a.data[i];
    } else {
      ADD_FAILURE() << key << ": unexpected dtype " << a.descr;
    }
    return out;
  }
  std::vector<uint8_t> u8(const std::string& key) const { return get(key).data; }
  std::vector<int32_t> ints(const std::string& key) const {
    std::vector<int32_t> out;
    for (float v : f(key)) out.push_back(static_cast<int32_t>(v));
    return out;
  }
  std::vector<Box> boxes(const std::string& key) const {
    const std::vector<float> v = f(key);
    std::vector<Box> out;
    for (size_t i = 0; i + 3 < v.size(); i += 4) out.push_back(Box{v[i], v[i + 1], v[i + 2], v[i + 3]});
    return out;
  }

 private:
  const NpyArray& get(const std::string& key) const {
    static const NpyArray empty;
    auto it = arrays_.find(key);
    if (it == arrays_.end()) {
      ADD_FAILURE() << "fixture has no array " << key;
      return empty;
    }
    return it->second;
  }
  std::map<std::string, NpyArray> arrays_;
};

// (C, H, W) -> (H, W, C).
inline std::vector<float> chw_to_hwc(const std::vector<float>& chw, int c, int h, int w) {
  std::vector<float> hwc(chw.size());
  for (int k = 0; k < c; ++k)
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        hwc[(static_cast<size_t>(y) * w + x) * c + k] = chw[(static_cast<size_t>(k) * h + y) * w + x];
  return hwc;
}

// |a - b| <= rel * |b| + abs, element by element, with the first failures reported.
inline void expect_near_all(const std::vector<float>& got, const std::vector<float>& want,
                            float rel, float abs, const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  int failures = 0;
  for (size_t i = 0; i < got.size() && failures < 5; ++i) {
    const float tol = rel * std::abs(want[i]) + abs;
    if (!(std::abs(got[i] - want[i]) <= tol)) {
      ADD_FAILURE() << what << "[" << i << "]: " << got[i] << " vs " << want[i];
      ++failures;
    }
  }
}

inline std::vector<float> flatten(const std::vector<Box>& boxes) {
  std::vector<float> v;
  for (const Box& b : boxes) v.insert(v.end(), {b.x1, b.y1, b.x2, b.y2});
  return v;
}

}  // namespace dfgap::engine::detect::testing
