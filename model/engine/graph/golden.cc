#include "model/engine/graph/golden.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "model/engine/test_scripts.h"

namespace dfgap::engine::graph::testing {
namespace {

// The golden NCHW [1, C, H, W] tensor for an NHWC [1, H, W, C] view.
Result<Tensor> nchw_for(const ModelFile& golden, const std::string& name, const Tensor& nhwc) {
  Result<Tensor> t = golden.tensor(name);
  if (!t) return t.error();
  const Shape& s = nhwc.shape;
  if (t->dtype != DType::kF32 || s.rank != 4 || !(t->shape == Shape{s[0], s[3], s[1], s[2]}) || s[0] != 1)
    return Error{name + ": golden shape does not match the graph's NHWC view"};
  return t;
}

}  // namespace

// DFGAP_CANDIDATE_MODEL / DFGAP_CANDIDATE_GOLDEN: deploy/check-model.sh runs the parity tests on
// a model before it replaces the shipped one.
std::string golden_path() {
  const char* env = std::getenv("DFGAP_CANDIDATE_GOLDEN");
  return env && *env ? env : DFGAP_GRAPH_GOLDEN_FILE;
}

std::string weights_path() {
  const char* env = std::getenv("DFGAP_CANDIDATE_MODEL");
  return env && *env ? env : test_scripts::source_dir() + "/model/weights/dfgap-edge.dfgap";
}

Status load_nhwc(const ModelFile& golden, const std::string& name, const Tensor& into) {
  Result<Tensor> t = nchw_for(golden, name, into);
  if (!t) return t.error();
  const int64_t h = into.shape[1], w = into.shape[2], c = into.shape[3];
  const float* src = t->as<const float>();
  float* dst = into.as<float>();
  for (int64_t ch = 0; ch < c; ++ch)
    for (int64_t i = 0; i < h * w; ++i) dst[i * c + ch] = src[ch * h * w + i];
  return Status::Ok();
}

static void note(Parity& p, double a, double b) {
  if (!std::isfinite(a)) p.max_abs_diff = INFINITY;
  p.max_abs_diff = std::max(p.max_abs_diff, std::abs(a - b));
  p.max_abs_want = std::max(p.max_abs_want, std::abs(b));
}

Result<Parity> compare_flat(const ModelFile& golden, const std::string& name, const Tensor& got) {
  Result<Tensor> t = golden.tensor(name);
  if (!t) return t.error();
  if (t->dtype != DType::kF32 || t->shape.elements() != got.shape.elements())
    return Error{name + ": golden element count does not match the graph's tensor"};
  Parity p;
  const float *want = t->as<const float>(), *have = got.as<const float>();
  for (int64_t i = 0; i < got.shape.elements(); ++i) note(p, have[i], want[i]);
  return p;
}

Result<Parity> compare_nhwc(const ModelFile& golden, const std::string& name, const Tensor& got) {
  Result<Tensor> t = nchw_for(golden, name, got);
  if (!t) return t.error();
  const int64_t h = got.shape[1], w = got.shape[2], c = got.shape[3];
  const float *want = t->as<const float>(), *have = got.as<const float>();
  Parity p;
  for (int64_t ch = 0; ch < c; ++ch)
    for (int64_t i = 0; i < h * w; ++i) note(p, have[i * c + ch], want[ch * h * w + i]);
  return p;
}

}  // namespace dfgap::engine::graph::testing
