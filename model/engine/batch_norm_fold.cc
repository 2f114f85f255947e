#include "model/engine/batch_norm_fold.h"

#include <cmath>
#include <string>

namespace dfgap::engine {

Status fold_batch_norm(std::span<const float> w_ohwi, std::span<const float> bias, std::span<const float> gamma,
                       std::span<const float> beta, std::span<const float> mean, std::span<const float> var,
                       float eps, std::span<float> w_out, std::span<float> b_out) {
  const size_t channels = gamma.size();
  if (channels == 0 || beta.size() != channels || mean.size() != channels || var.size() != channels)
    return Error{"batch norm: gamma, beta, mean and var need one value per output channel (" +
                 std::to_string(gamma.size()) + ", " + std::to_string(beta.size()) + ", " +
                 std::to_string(mean.size()) + ", " + std::to_string(var.size()) + ")"};
  if (w_ohwi.size() % channels != 0 || w_out.size() != w_ohwi.size())
    return Error{"batch norm: " + std::to_string(w_ohwi.size()) + " conv weights do not split into " +
                 std::to_string(channels) + " output channels"};
  if ((!bias.empty() && bias.size() != channels) || b_out.size() != channels)
    return Error{"batch norm: the conv bias needs one value per output channel"};
  const size_t per_channel = w_ohwi.size() / channels;
  for (size_t o = 0; o < channels; ++o) {
    const double v = static_cast<double>(var[o]) + eps;
    if (!(v > 0)) return Error{"batch norm: var + eps of channel " + std::to_string(o) + " is not positive"};
    const double s = gamma[o] / std::sqrt(v);
    for (size_t k = 0; k < per_channel; ++k)
      w_out[o * per_channel + k] = static_cast<float>(w_ohwi[o * per_channel + k] * s);
    const double b = bias.empty() ? 0.0 : bias[o];
    b_out[o] = static_cast<float>((b - mean[o]) * s + beta[o]);
  }
  return Status::Ok();
}

}  // namespace dfgap::engine
