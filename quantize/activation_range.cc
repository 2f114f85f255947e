#include "quantize/activation_range.h"

#include <algorithm>
#include <cmath>

namespace dfgap::quantize {

namespace {
// Below this a scale only resolves float rounding noise, and tiny output scales push the
// layers' requantization scales past what the kernels accept.
constexpr float kMinScale = 0x1.0p-24f;
}  // namespace

ActivationQuantization quantization_for_range(float lo, float hi) {
  lo = std::min(lo, 0.0f);
  hi = std::max(hi, 0.0f);
  const float width = hi - lo;
  if (!(width > 0.0f) || !std::isfinite(width)) return {1.0f, 0};
  const float scale = std::max(width / 255.0f, kMinScale);
  const float zp = std::nearbyint(-128.0f - lo / scale);
  return {scale, static_cast<int32_t>(std::clamp(zp, -128.0f, 127.0f))};
}

int8_t quantize_value(float x, ActivationQuantization q) {
  const float v = std::nearbyint(x / q.scale) + static_cast<float>(q.zero_point);
  return static_cast<int8_t>(std::clamp(v, -128.0f, 127.0f));
}

float dequantize_value(int8_t q, ActivationQuantization p) {
  return p.scale * static_cast<float>(static_cast<int32_t>(q) - p.zero_point);
}

}  // namespace dfgap::quantize
