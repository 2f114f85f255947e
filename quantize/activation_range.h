#pragma once
// Per-tensor asymmetric int8 quantization of an activation: real = scale * (q - zero_point),
// q in [-128, 127]. The range always contains 0 so that zero padding and ReLU's floor are exact.
#include <cstdint>

namespace dfgap::quantize {

struct ActivationQuantization {
  float scale = 1.0f;
  int32_t zero_point = 0;
};

// [lo, hi] -> scale and zero point. A range of width 0 (a tensor that was always 0 during
// calibration) gets scale 1 so that every later requantization scale stays finite.
ActivationQuantization quantization_for_range(float lo, float hi);

int8_t quantize_value(float x, ActivationQuantization q);
float dequantize_value(int8_t q, ActivationQuantization p);

}  // namespace dfgap::quantize
