#include "model/engine/detect/gram_schmidt.h"

#include <algorithm>
#include <cmath>

namespace dfgap::engine::detect {

namespace {
float norm3(const float* v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }
}  // namespace

void gram_schmidt(const float* a1, const float* a2, float* r, float eps) {
  float x[3], y[3], z[3];
  const float nx = std::max(norm3(a1), eps);
  for (int i = 0; i < 3; ++i) x[i] = a1[i] / nx;
  const float dot = x[0] * a2[0] + x[1] * a2[1] + x[2] * a2[2];
  for (int i = 0; i < 3; ++i) y[i] = a2[i] - dot * x[i];
  const float ny = std::max(norm3(y), eps);
  for (float& v : y) v /= ny;
  z[0] = x[1] * y[2] - x[2] * y[1];
  z[1] = x[2] * y[0] - x[0] * y[2];
  z[2] = x[0] * y[1] - x[1] * y[0];
  for (int i = 0; i < 3; ++i) {
    r[3 * i + 0] = x[i];
    r[3 * i + 1] = y[i];
    r[3 * i + 2] = z[i];
  }
}

}  // namespace dfgap::engine::detect
