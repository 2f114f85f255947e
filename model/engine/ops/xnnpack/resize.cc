#include "model/engine/ops/xnnpack/resize.h"

namespace dfgap::engine::ops::xnn {

Result<Operator> resize_bilinear2x_f32(const ThreadPool& pool, const Tensor& input, const Tensor& output) {
  if (Status s = check_resize_bilinear2x(input, output); !s) return s.error();
  const auto c = static_cast<size_t>(input.shape[3]);
  const auto h = static_cast<size_t>(input.shape[1]), w = static_cast<size_t>(input.shape[2]);
  xnn_operator_t raw = nullptr;
  const xnn_status cs = xnn_create_resize_bilinear2d_nhwc_f32(c, c, c, 0, &raw);
  return set_up_operator(pool, cs, raw, "xnn_create_resize_bilinear2d_nhwc_f32",
                         "xnn_setup_resize_bilinear2d_nhwc_f32", [&](xnn_operator_t op) {
                           return xnn_setup_resize_bilinear2d_nhwc_f32(op, static_cast<size_t>(input.shape[0]), h, w,
                                                                      2 * h, 2 * w, input.as<const float>(),
                                                                      output.as<float>(), pool.get());
                         });
}

}  // namespace dfgap::engine::ops::xnn
