#include "quantize/weight_quantization.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "model/engine/ops/quantized.h"

namespace dfgap::quantize {

namespace {
// The kernels compute input_scale * weight_scale / output_scale in float, in this order; keep a
// margin of one binade from the bounds so that order and rounding cannot cross them.
constexpr float kMinRequant = engine::ops::kMinRequantizationScale * 2.0f;
constexpr float kMaxRequant = engine::ops::kMaxRequantizationScale * 0.5f;
}  // namespace

Result<QuantizedLayer> quantize_layer(std::span<const float> weights, int64_t channels,
                                      std::span<const float> bias, ActivationQuantization input,
                                      ActivationQuantization output, const std::string& what) {
  if (channels <= 0 || weights.size() % static_cast<size_t>(channels) != 0)
    return Error{what + ": " + std::to_string(weights.size()) + " weights do not split into " +
                 std::to_string(channels) + " output channels"};
  if (!bias.empty() && bias.size() != static_cast<size_t>(channels))
    return Error{what + ": " + std::to_string(bias.size()) + " biases for " + std::to_string(channels) +
                 " output channels"};
  const size_t per = weights.size() / static_cast<size_t>(channels);
  // The smallest weight scale whose requantization scale the kernels still accept.
  const float floor_scale = kMinRequant * output.scale / input.scale;
  const float ceil_scale = kMaxRequant * output.scale / input.scale;

  QuantizedLayer q;
  q.weights.resize(weights.size());
  q.weight_scales.resize(static_cast<size_t>(channels));
  q.bias.assign(static_cast<size_t>(channels), 0);
  for (size_t c = 0; c < static_cast<size_t>(channels); ++c) {
    const std::span<const float> w = weights.subspan(c * per, per);
    float amax = 0.0f;
    for (float v : w) {
      if (!std::isfinite(v)) return Error{what + ": channel " + std::to_string(c) + " has a non-finite weight"};
      amax = std::max(amax, std::fabs(v));
    }
    if (amax == 0.0f) ++q.zero_range_channels;
    float scale = std::max(amax / 127.0f, floor_scale);
    if (!(scale > 0.0f) || !std::isfinite(scale))
      return Error{what + ": channel " + std::to_string(c) + ": no weight scale gives a requantization scale the "
                   "int8 kernels accept (input scale " + std::to_string(input.scale) + ", output scale " +
                   std::to_string(output.scale) + ")"};
    if (scale >= ceil_scale)
      return Error{what + ": channel " + std::to_string(c) + ": requantization scale " +
                   std::to_string(input.scale * scale / output.scale) + " is too large for the int8 kernels "
                   "(the output range is too narrow for this layer)"};
    q.weight_scales[c] = scale;
    for (size_t i = 0; i < per; ++i) {
      const float v = std::nearbyint(w[i] / scale);
      q.weights[c * per + i] = static_cast<int8_t>(std::clamp(v, -127.0f, 127.0f));
    }
    if (!bias.empty()) {
      if (!std::isfinite(bias[c])) return Error{what + ": bias " + std::to_string(c) + " is not finite"};
      const double b = std::nearbyint(static_cast<double>(bias[c]) /
                                      (static_cast<double>(input.scale) * static_cast<double>(scale)));
      constexpr double lo = std::numeric_limits<int32_t>::min(), hi = std::numeric_limits<int32_t>::max();
      if (b < lo || b > hi) ++q.saturated_bias;
      q.bias[c] = static_cast<int32_t>(std::clamp(b, lo, hi));
    }
  }
  return q;
}

std::vector<float> dequantize_weights(const QuantizedLayer& q, int64_t channels) {
  std::vector<float> out(q.weights.size());
  const size_t per = q.weights.size() / static_cast<size_t>(channels);
  for (size_t i = 0; i < out.size(); ++i)
    out[i] = q.weight_scales[i / per] * static_cast<float>(q.weights[i]);
  return out;
}

}  // namespace dfgap::quantize
