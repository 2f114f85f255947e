#include "model/engine/detect/keypoint_encoding.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace dfgap::engine::detect {

namespace {

// _legendre: P_l^m(x) without the Condon-Shortley phase by the standard recurrences, in the
// reference's float32 expression order.
float legendre(int l, int m, float x) {
  const float s = std::sqrt(std::max(1.0f - x * x, 1e-12f));
  float pmm = 1.0f;
  for (int i = 1; i <= m; ++i) pmm = pmm * static_cast<float>(2 * i - 1) * s;
  if (l == m) return pmm;
  float pm1 = x * static_cast<float>(2 * m + 1) * pmm;
  if (l == m + 1) return pm1;
  for (int ll = m + 2; ll <= l; ++ll) {
    const float pll = (x * static_cast<float>(2 * ll - 1) * pm1 - static_cast<float>(ll + m - 1) * pmm) /
                      static_cast<float>(ll - m);
    pmm = pm1;
    pm1 = pll;
  }
  return pm1;
}

double factorial(int n) {
  double f = 1;
  for (int i = 2; i <= n; ++i) f *= i;
  return f;
}

// _norm: N_l^m = sqrt((2l + 1) / (4 pi) (l - m)! / (l + m)!), a Python float.
double sh_norm(int l, int m) {
  return std::sqrt((2 * l + 1) / (4 * std::numbers::pi) * factorial(l - m) / factorial(l + m));
}

}  // namespace

Spherical spherical_coordinates(const float* p) {
  const float x = p[0], y = p[1], z = p[2];
  const float rho = std::sqrt(x * x + y * y + z * z + 1e-9f);
  return Spherical{rho, std::acos(std::clamp(z / rho, -1.0f, 1.0f)), std::atan2(y, x)};
}

// linspace's CPU kernel: the first half from the start, the second from the end.
void rbf_centers(float lo, float hi, int n, float* centers) {
  if (n == 1) {
    centers[0] = lo;
    return;
  }
  const float step = (hi - lo) / static_cast<float>(n - 1);
  const int half = n / 2;
  for (int i = 0; i < n; ++i)
    centers[i] = i < half ? lo + step * static_cast<float>(i)
                          : hi - step * static_cast<float>(n - i - 1);
}

void rbf(float rho, const float* centers, int n, float sigma, float* out) {
  const float denom = static_cast<float>(2.0 * static_cast<double>(sigma) * static_cast<double>(sigma));
  for (int i = 0; i < n; ++i) {
    const float d = rho - centers[i];
    out[i] = std::exp(-(d * d) / denom);
  }
}

void real_spherical_harmonics(float theta, float phi, float* out) {
  const float ct = std::cos(theta);
  int i = 0;
  for (int l = 0; l <= kShMaxDegree; ++l) {
    const int row = i + l;  // out[row + m] is Y_l^m, m = -l..l
    for (int m = 0; m <= l; ++m) {
      const float p = legendre(l, m, ct);
      if (m == 0) {
        out[row] = static_cast<float>(sh_norm(l, 0)) * p;
      } else {
        const float k = static_cast<float>(std::numbers::sqrt2 * sh_norm(l, m)) * p;
        out[row + m] = k * std::cos(static_cast<float>(m) * phi);
        out[row - m] = k * std::sin(static_cast<float>(m) * phi);
      }
    }
    i += 2 * l + 1;
  }
}

}  // namespace dfgap::engine::detect
