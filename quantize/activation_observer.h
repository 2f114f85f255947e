#pragma once
// What calibration learns about one activation tensor, and the int8 range chosen from it.
// Two passes over the calibration frames: the first finds the tensor's min and max, the second
// fills a histogram over exactly that range. Two passes keep the histogram's bins fixed (no
// re-binning as the range grows, as one-pass observers must), so the choice depends only on the
// frames, not on their order.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "common/result.h"
#include "quantize/activation_range.h"

namespace dfgap::quantize {

enum class CalibrationMethod { kMinMax, kPercentile, kMse };

struct CalibrationOptions {
  CalibrationMethod method = CalibrationMethod::kMse;
  double percentile = 99.99;  // kPercentile: the range keeps this share of values on each side
  int bins = 2048;
};

// "minmax", "percentile", "mse"; anything else is an error naming the accepted values.
Result<CalibrationMethod> parse_calibration_method(const std::string& name);
const char* calibration_method_name(CalibrationMethod m);

class ActivationObserver {
 public:
  // Pass 1. A non-finite value is an error: a calibration frame that makes NaN would otherwise
  // silently set the range.
  Status observe_range(std::span<const float> values);
  // Pass 2, after every frame went through pass 1.
  void begin_histogram(int bins);
  void observe_histogram(std::span<const float> values);

  ActivationQuantization choose(const CalibrationOptions& options) const;
  float min() const { return min_; }
  float max() const { return max_; }
  int64_t count() const { return count_; }

 private:
  float bin_centre(size_t i) const;
  float percentile_value(double share) const;
  struct ErrorTable {
    std::vector<double> centre, n, x, xx;
  };
  ErrorTable error_table() const;
  // Expected squared error per value of quantizing the histogram with q.
  double histogram_mse(const ErrorTable& t, ActivationQuantization q) const;

  float min_ = 0.0f;
  float max_ = 0.0f;
  int64_t count_ = 0;
  std::vector<int64_t> histogram_;
  int64_t histogram_count_ = 0;
};

// Signal to quantization-noise ratio in dB, 10 log10(sum ref^2 / sum (ref - test)^2): what the
// sensitivity report ranks layers by. +inf when test equals ref.
double sqnr_db(std::span<const float> ref, std::span<const float> test);

}  // namespace dfgap::quantize
