#include "model/engine/ops/attention.h"

#include <cmath>
#include <string>

#include <Eigen/Core>

#include "model/engine/ops/activation.h"
#include "model/engine/ops/check.h"

namespace dfgap::engine::ops {

namespace {

// The shapes checked; the scratch must hold `scratch_floats(n, hd)`.
template <class ScratchFloats>
Status check_attention(const Tensor& qkv, int heads, const Tensor& scratch, const Tensor& output,
                       ScratchFloats scratch_floats) {
  if (Status s = check_tensor(qkv, DType::kF32, 3, "attention qkv"); !s) return s;
  if (Status s = check_tensor(output, DType::kF32, 3, "attention output"); !s) return s;
  if (Status s = check_tensor(scratch, DType::kF32, -1, "attention scratch"); !s) return s;
  const int64_t b = qkv.shape[0], n = qkv.shape[1], d3 = qkv.shape[2], d = d3 / 3;
  if (heads < 1 || d3 % 3 || d % heads)
    return Error{"attention: qkv " + shape_string(qkv.shape) + " does not split into 3 x " +
                 std::to_string(heads) + " heads"};
  if (Status s = check_shape(output, Shape{b, n, d}, "attention output"); !s) return s;
  const int64_t want = scratch_floats(n, d / heads);
  if (scratch.shape.elements() < want)
    return Error{"attention scratch: " + std::to_string(scratch.shape.elements()) + " floats, want " +
                 std::to_string(want)};
  return Status::Ok();
}

}  // namespace

Status attention(const Tensor& qkv, int heads, const Tensor& scratch, const Tensor& output) {
  if (Status s = check_attention(qkv, heads, scratch, output, [](int64_t n, int64_t) { return n * n; }); !s) return s;
  using Rows = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using ConstView = Eigen::Map<const Rows, 0, Eigen::OuterStride<>>;
  using View = Eigen::Map<Rows, 0, Eigen::OuterStride<>>;
  const Eigen::Index b = qkv.shape[0], n = qkv.shape[1], d3 = qkv.shape[2], d = d3 / 3, hd = d / heads;
  const float scale = 1.0f / std::sqrt(static_cast<float>(hd));
  Eigen::Map<Rows> scores(scratch.as<float>(), n, n);
  for (Eigen::Index bi = 0; bi < b; ++bi) {
    const float* base = qkv.as<const float>() + bi * n * d3;
    for (Eigen::Index h = 0; h < heads; ++h) {
      const ConstView q(base + h * hd, n, hd, Eigen::OuterStride<>(d3));
      const ConstView k(base + d + h * hd, n, hd, Eigen::OuterStride<>(d3));
      const ConstView v(base + 2 * d + h * hd, n, hd, Eigen::OuterStride<>(d3));
      scores.noalias() = (q * scale) * k.transpose();
      for (Eigen::Index i = 0; i < n; ++i) {
        auto row = scores.row(i).array();
        row = (row - row.maxCoeff()).exp();
        row *= 1.0f / row.sum();
      }
      View out(output.as<float>() + bi * n * d + h * hd, n, hd, Eigen::OuterStride<>(d));
      out.noalias() = scores * v;
    }
  }
  return Status::Ok();
}

Status attention_ref(const Tensor& qkv, int heads, const Tensor& scratch, const Tensor& output) {
  if (Status s = check_attention(qkv, heads, scratch, output, [](int64_t n, int64_t hd) { return n + hd; }); !s)
    return s;
  const int64_t b = qkv.shape[0], n = qkv.shape[1], d3 = qkv.shape[2], d = d3 / 3;
  const int64_t hd = d / heads;
  const float scale = 1.0f / std::sqrt(static_cast<float>(hd));
  float* scores = scratch.as<float>();
  float* q = scores + n;
  for (int64_t bi = 0; bi < b; ++bi) {
    const float* base = qkv.as<const float>() + bi * n * d3;
    for (int64_t h = 0; h < heads; ++h)
      for (int64_t i = 0; i < n; ++i) {
        for (int64_t e = 0; e < hd; ++e) q[e] = base[i * d3 + h * hd + e] * scale;
        for (int64_t j = 0; j < n; ++j) {
          const float* k = base + j * d3 + d + h * hd;
          float dot = 0.0f;
          for (int64_t e = 0; e < hd; ++e) dot += q[e] * k[e];
          scores[j] = dot;
        }
        softmax_row(scores, n, scores);
        float* out = output.as<float>() + (bi * n + i) * d + h * hd;
        for (int64_t e = 0; e < hd; ++e) out[e] = 0.0f;
        for (int64_t j = 0; j < n; ++j) {
          const float* v = base + j * d3 + 2 * d + h * hd;
          for (int64_t e = 0; e < hd; ++e) out[e] += scores[j] * v[e];
        }
      }
  }
  return Status::Ok();
}

}  // namespace dfgap::engine::ops
