#include "model/engine/detect/mask_head.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace dfgap::engine::detect {

void deconv_weight_from_torch(const float* torch_weight, int cin, int cout, float* ohwi) {
  const auto ci = static_cast<size_t>(cin), co = static_cast<size_t>(cout);
  for (size_t i = 0; i < ci; ++i)
    for (size_t o = 0; o < co; ++o)
      for (size_t k = 0; k < 4; ++k) ohwi[(o * 4 + k) * ci + i] = torch_weight[(i * co + o) * 4 + k];
}

void deconv2x2_relu(const float* in, int h, int w, int cin, const float* weight, const float* bias,
                    int cout, float* out) {
  const auto ci = static_cast<size_t>(cin), co = static_cast<size_t>(cout);
  const size_t out_w = 2 * static_cast<size_t>(w);
  for (size_t y = 0; y < static_cast<size_t>(h); ++y) {
    for (size_t x = 0; x < static_cast<size_t>(w); ++x) {
      const float* px = in + (y * static_cast<size_t>(w) + x) * ci;
      for (size_t k = 0; k < 4; ++k) {
        float* o = out + ((2 * y + k / 2) * out_w + 2 * x + k % 2) * co;
        for (size_t oc = 0; oc < co; ++oc) {
          const float* wt = weight + (oc * 4 + k) * ci;
          float acc = bias[oc];
          for (size_t i = 0; i < ci; ++i) acc += px[i] * wt[i];
          o[oc] = std::max(acc, 0.0f);
        }
      }
    }
  }
}

void mask_probabilities(const float* logits, int m, int classes, int label, float* probs) {
  const size_t n = static_cast<size_t>(m) * static_cast<size_t>(m);
  for (size_t p = 0; p < n; ++p) {
    const float x = logits[p * static_cast<size_t>(classes) + static_cast<size_t>(label)];
    probs[p] = 1.0f / (1.0f + std::exp(-x));
  }
}

}  // namespace dfgap::engine::detect
