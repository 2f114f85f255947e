#include "model/engine/detect/xnnpack/mask_head.h"

#include <limits>
#include <string>

namespace dfgap::engine::detect::xnn {

Result<ops::xnn::Operator> deconv2x2_relu(const ops::xnn::ThreadPool& pool, const Tensor& input, const Tensor& weights,
                                          const Tensor& bias, const Tensor& output) {
  const Shape &x = input.shape, &w = weights.shape, &y = output.shape;
  const bool f32 = input.dtype == DType::kF32 && weights.dtype == DType::kF32 && bias.dtype == DType::kF32 &&
                   output.dtype == DType::kF32;
  if (!f32 || x.rank != 4 || w.rank != 4 || y.rank != 4 || w[1] != 2 || w[2] != 2 || w[3] != x[3] ||
      !(bias.shape == Shape{w[0]}) || !(y == Shape{x[0], 2 * x[1], 2 * x[2], w[0]}) || x.elements() <= 0 ||
      w.elements() <= 0)
    return Error{"deconv2x2_relu: needs f32 input [n, h, w, cin], weights [cout, 2, 2, cin], bias [cout], output "
                 "[n, 2h, 2w, cout]"};
  const auto cin = static_cast<size_t>(x[3]), cout = static_cast<size_t>(w[0]);
  xnn_operator_t raw = nullptr;
  // XNNPACK's deconvolution weights are [groups, out, kh, kw, in]: OHWI as stored
  const xnn_status cs = xnn_create_deconvolution2d_nhwc_f32(
      0, 0, 0, 0, 2, 2, 2, 2, 1, 1, 1, cin, cout, cin, cout, weights.as<const float>(), bias.as<const float>(), 0.0f,
      std::numeric_limits<float>::infinity(), 0, &raw);
  const auto n = static_cast<size_t>(x[0]), h = static_cast<size_t>(x[1]), wd = static_cast<size_t>(x[2]);
  return ops::xnn::set_up_operator(pool, cs, raw, "xnn_create_deconvolution2d_nhwc_f32",
                                   "xnn_setup_deconvolution2d_nhwc_f32", [&](xnn_operator_t op) {
                                     return xnn_setup_deconvolution2d_nhwc_f32(op, n, h, wd, 0, 0,
                                                                               input.as<const float>(),
                                                                               output.as<float>(), pool.get());
                                   });
}

}  // namespace dfgap::engine::detect::xnn
