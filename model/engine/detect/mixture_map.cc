#include "model/engine/detect/mixture_map.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>

namespace dfgap::engine::detect {

void coordinate_grid(int h, int w, int channels, int channel, float* map) {
  for (int y = 0; y < h; ++y) {
    const float gy = (static_cast<float>(y) + 0.5f) / static_cast<float>(h);
    for (int x = 0; x < w; ++x) {
      float* px = map + (static_cast<size_t>(y) * static_cast<size_t>(w) + static_cast<size_t>(x)) *
                            static_cast<size_t>(channels) + static_cast<size_t>(channel);
      px[0] = (static_cast<float>(x) + 0.5f) / static_cast<float>(w);
      px[1] = gy;
    }
  }
}

void mixture_components(const float* raw_mu, const float* raw_sigma2, const float* raw_rho, int k,
                        float rho_max, float* mu, float* sigma, float* rho) {
  for (int i = 0; i < 2 * k; ++i) {
    mu[i] = std::exp(std::min(raw_mu[i], 1.0f));
    sigma[i] = std::sqrt(1.0f / (1.0f + std::exp(-raw_sigma2[i])) + 1e-6f);
  }
  for (int i = 0; i < k; ++i) rho[i] = rho_max * std::tanh(raw_rho[i]);
}

void mixture_density_map(const float* mu, const float* sigma, const float* rho, int k,
                         const float* pi_logits, const float* bg_logit, int h, int w, float* out) {
  mixture_density_rows(mu, sigma, rho, k, pi_logits, bg_logit, h, w, 0, h, out);
}

// gaussian_log_density's expressions in their order, then exp, so the float32 rounding
// follows the reference's step by step; its normalising term, the same for every pixel, is
// computed once per component.
void mixture_density_rows(const float* mu, const float* sigma, const float* rho, int k,
                          const float* pi_logits, const float* bg_logit, int h, int w, int y_begin, int y_end,
                          float* out) {
  const auto kk = static_cast<size_t>(std::clamp(k, 0, kMaxMixtureComponents));
  const float two_pi = static_cast<float>(2.0 * std::numbers::pi);
  float log_norm[kMaxMixtureComponents];
  for (size_t j = 0; j < kk; ++j) {
    const float r = rho[j];
    log_norm[j] = std::log(two_pi * sigma[2 * j] * sigma[2 * j + 1] * std::sqrt(1.0f - r * r));
  }
  for (int y = y_begin; y < y_end; ++y) {
    const float gy = (static_cast<float>(y) + 0.5f) / static_cast<float>(h);
    for (int x = 0; x < w; ++x) {
      const float gx = (static_cast<float>(x) + 0.5f) / static_cast<float>(w);
      const size_t pixel = static_cast<size_t>(y) * static_cast<size_t>(w) + static_cast<size_t>(x);
      const float* logits = pi_logits + pixel * kk;
      float* o = out + pixel * (kk + 1);
      const float top = *std::max_element(logits, logits + kk);
      float sum = 0.0f;
      for (size_t j = 0; j < kk; ++j) sum += (o[j] = std::exp(logits[j] - top));
      for (size_t j = 0; j < kk; ++j) {
        const float sx = sigma[2 * j], sy = sigma[2 * j + 1], r = rho[j];
        const float dx = (gx - mu[2 * j]) / sx;
        const float dy = (gy - mu[2 * j + 1]) / sy;
        const float one_minus = 1.0f - r * r;
        const float z = (dx * dx + dy * dy - 2.0f * r * dx * dy) / (2.0f * one_minus);
        const float log_p = -z - log_norm[j];
        o[j] = o[j] / sum * std::exp(log_p);
      }
      o[kk] = 1.0f / (1.0f + std::exp(-bg_logit[pixel]));
    }
  }
}

}  // namespace dfgap::engine::detect
