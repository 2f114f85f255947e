#pragma once
// The mixture probability model's density map (paper eqs 1-4 as mixture.py computes them):
// from the branch outputs to P = [pi_k p_k(x, y)]_k ++ P_bg, NHWC (H, W, K + 1). The encode
// conv, the pooled mean and the linear / 1x1 branches before it are dense kernels.
namespace dfgap::engine::detect {

// mixture.coordinate_grid: pixel-centre coordinates ((x + 0.5) / w, (y + 0.5) / h) written into
// channels `channel` (x) and `channel + 1` (y) of an (h, w, channels) NHWC map, the
// "coordinate encoding" appended to the backbone features.
void coordinate_grid(int h, int w, int channels, int channel, float* map);

// The K components from the pooled branches' raw outputs: mu = exp(min(raw, 1)) (K x 2, x then
// y), sigma = sqrt(sigmoid(raw) + 1e-6) (K x 2), rho = rho_max tanh(raw) (K).
void mixture_components(const float* raw_mu, const float* raw_sigma2, const float* raw_rho, int k,
                        float rho_max, float* mu, float* sigma, float* rho);

// The most components the density map takes: its per-component constants live on the stack.
constexpr int kMaxMixtureComponents = 64;

// P (h, w, k + 1) NHWC from the components and the per-pixel branches, pi_logits (h, w, k)
// and bg_logit (h, w): channel j < k is softmax_k(pi)_j * exp(log p_j) (eqs 1-4), channel k is
// sigmoid(bg). k is 1..kMaxMixtureComponents.
void mixture_density_map(const float* mu, const float* sigma, const float* rho, int k,
                         const float* pi_logits, const float* bg_logit, int h, int w, float* out);
// mixture_density_map's rows [y_begin, y_end) only, the same values: how a graph splits it
// across threads.
void mixture_density_rows(const float* mu, const float* sigma, const float* rho, int k,
                          const float* pi_logits, const float* bg_logit, int h, int w, int y_begin, int y_end,
                          float* out);

}  // namespace dfgap::engine::detect
