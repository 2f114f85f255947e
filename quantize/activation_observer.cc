#include "quantize/activation_observer.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dfgap::quantize {

Result<CalibrationMethod> parse_calibration_method(const std::string& name) {
  if (name == "minmax") return CalibrationMethod::kMinMax;
  if (name == "percentile") return CalibrationMethod::kPercentile;
  if (name == "mse") return CalibrationMethod::kMse;
  return Error{"unknown calibration method '" + name + "' (use minmax, percentile or mse)"};
}

const char* calibration_method_name(CalibrationMethod m) {
  switch (m) {
    case CalibrationMethod::kMinMax: return "minmax";
    case CalibrationMethod::kPercentile: return "percentile";
    case CalibrationMethod::kMse: return "mse";
  }
  return "?";
}

Status ActivationObserver::observe_range(std::span<const float> values) {
  for (float v : values) {
    if (!std::isfinite(v)) return Error{"a calibration value is not finite (" + std::to_string(v) + ")"};
    if (count_ == 0) {
      min_ = max_ = v;
    } else {
      min_ = std::min(min_, v);
      max_ = std::max(max_, v);
    }
    ++count_;
  }
  return Status::Ok();
}

void ActivationObserver::begin_histogram(int bins) {
  histogram_.assign(static_cast<size_t>(std::max(bins, 1)), 0);
  histogram_count_ = 0;
}

void ActivationObserver::observe_histogram(std::span<const float> values) {
  const double width = static_cast<double>(max_) - static_cast<double>(min_);
  const size_t n = histogram_.size();
  for (float v : values) {
    size_t i = 0;
    if (width > 0.0) {
      const double at = (static_cast<double>(v) - min_) / width * static_cast<double>(n);
      i = static_cast<size_t>(std::clamp(at, 0.0, static_cast<double>(n - 1)));
    }
    ++histogram_[i];
    ++histogram_count_;
  }
}

float ActivationObserver::bin_centre(size_t i) const {
  const double width = (static_cast<double>(max_) - min_) / static_cast<double>(histogram_.size());
  return static_cast<float>(min_ + (static_cast<double>(i) + 0.5) * width);
}

// The value below which `share` of the histogram's values lie (bin resolution).
float ActivationObserver::percentile_value(double share) const {
  const double target = share * static_cast<double>(histogram_count_);
  double seen = 0.0;
  for (size_t i = 0; i < histogram_.size(); ++i) {
    seen += static_cast<double>(histogram_[i]);
    if (seen >= target) return bin_centre(i);
  }
  return max_;
}

// Prefix sums over the bins of n, n x and n x^2 (x the bin centre), so that the error of any
// clip range is O(log bins): values below the range cost (x - lo)^2, above it (x - hi)^2, inside
// it the rounding noise scale^2 / 12.
ActivationObserver::ErrorTable ActivationObserver::error_table() const {
  ErrorTable t;
  const size_t n = histogram_.size();
  t.centre.resize(n);
  t.n.assign(n + 1, 0.0);
  t.x.assign(n + 1, 0.0);
  t.xx.assign(n + 1, 0.0);
  for (size_t i = 0; i < n; ++i) {
    const double c = bin_centre(i), k = static_cast<double>(histogram_[i]);
    t.centre[i] = c;
    t.n[i + 1] = t.n[i] + k;
    t.x[i + 1] = t.x[i] + k * c;
    t.xx[i + 1] = t.xx[i] + k * c * c;
  }
  return t;
}

double ActivationObserver::histogram_mse(const ErrorTable& t, ActivationQuantization q) const {
  const double lo = q.scale * (-128.0 - q.zero_point), hi = q.scale * (127.0 - q.zero_point);
  // bins [0, a) lie below lo, [b, n) above hi
  const size_t a = static_cast<size_t>(std::lower_bound(t.centre.begin(), t.centre.end(), lo) - t.centre.begin());
  const size_t b = static_cast<size_t>(std::upper_bound(t.centre.begin(), t.centre.end(), hi) - t.centre.begin());
  const size_t n = t.centre.size();
  const double below = t.xx[a] - 2.0 * lo * t.x[a] + lo * lo * t.n[a];
  const double above = (t.xx[n] - t.xx[b]) - 2.0 * hi * (t.x[n] - t.x[b]) + hi * hi * (t.n[n] - t.n[b]);
  const double inside = (t.n[b] - t.n[a]) * static_cast<double>(q.scale) * q.scale / 12.0;
  return (below + above + inside) / std::max(t.n[n], 1.0);
}

ActivationQuantization ActivationObserver::choose(const CalibrationOptions& options) const {
  if (count_ == 0) return quantization_for_range(0.0f, 0.0f);
  const bool have_histogram = histogram_count_ > 0;
  switch (options.method) {
    case CalibrationMethod::kMinMax:
      break;
    case CalibrationMethod::kPercentile:
      if (!have_histogram) break;
      return quantization_for_range(percentile_value(1.0 - options.percentile / 100.0),
                                    percentile_value(options.percentile / 100.0));
    case CalibrationMethod::kMse: {
      if (!have_histogram) break;
      // Each end of the range shrunk on its own (activations are rarely symmetric: a ReLU's
      // are all positive, a residual's have one long tail), 100 steps each.
      const ErrorTable table = error_table();
      ActivationQuantization best = quantization_for_range(min_, max_);
      double best_error = histogram_mse(table, best);
      for (int i = 100; i >= 1; --i) {
        for (int j = 100; j >= 1; --j) {
          const ActivationQuantization q = quantization_for_range(min_ * static_cast<float>(i) / 100.0f,
                                                                  max_ * static_cast<float>(j) / 100.0f);
          const double e = histogram_mse(table, q);
          if (e < best_error) {
            best_error = e;
            best = q;
          }
        }
      }
      return best;
    }
  }
  return quantization_for_range(min_, max_);
}

double sqnr_db(std::span<const float> ref, std::span<const float> test) {
  double signal = 0.0, noise = 0.0;
  const size_t n = std::min(ref.size(), test.size());
  for (size_t i = 0; i < n; ++i) {
    signal += static_cast<double>(ref[i]) * ref[i];
    const double d = static_cast<double>(ref[i]) - test[i];
    noise += d * d;
  }
  if (noise == 0.0) return std::numeric_limits<double>::infinity();
  if (signal == 0.0) return -std::numeric_limits<double>::infinity();
  return 10.0 * std::log10(signal / noise);
}

}  // namespace dfgap::quantize
