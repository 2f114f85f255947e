#pragma once
// Weights and biases of one int8 layer, as XNNPACK's qc8 operators and ops/quantized.h take them:
// int8 weights symmetric per output channel (axis 0, zero point 0, values in [-127, 127] so that
// -w is representable and the kernels' sums stay symmetric), int32 biases in units of
// input_scale * weight_scale[c]. The requantization scale input_scale * weight_scale[c] /
// output_scale of every channel is kept inside what the kernels accept
// (ops::kMinRequantizationScale .. kMaxRequantizationScale): a channel whose weights are all (or
// almost all) zero gets the smallest weight scale the kernels accept instead of a scale near 0,
// and a layer whose scales cannot be brought into range is refused with the channel named.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "common/result.h"
#include "quantize/activation_range.h"

namespace dfgap::quantize {

struct QuantizedLayer {
  std::vector<int8_t> weights;          // same element order as the float weights
  std::vector<float> weight_scales;     // one per output channel
  std::vector<int32_t> bias;            // one per output channel (zeros when the layer has none)
  int zero_range_channels = 0;          // channels whose weights were all zero
  int saturated_bias = 0;               // biases clamped to the int32 range
};

// weights: [channels, ...] row-major (OIHW or OHWI: only axis 0 matters); bias: empty or one
// value per channel. `what` names the layer in errors.
Result<QuantizedLayer> quantize_layer(std::span<const float> weights, int64_t channels,
                                      std::span<const float> bias, ActivationQuantization input,
                                      ActivationQuantization output, const std::string& what);

// The float value each int8 weight stands for (for SQNR and the tests).
std::vector<float> dequantize_weights(const QuantizedLayer& q, int64_t channels);

}  // namespace dfgap::quantize
