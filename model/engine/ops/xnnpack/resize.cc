#include "model/engine/ops/xnnpack/resize.h"

namespace dfgap::engine::ops::xnn {

Result<Operator> resize_bilinear2x_f32(const ThreadPool& pool, const Tensor& input, const Tensor& output) {
  if (Status s = check_resize_bilinear2x(input, output); !s) return s.error();
  const auto c = static_cast<size_t>(input.shape[3]);
  xnn_operator_t raw = nullptr;
  const xnn_status cs = xnn_create_resize_bilinear2d_nhwc_f32(c, c, c, 0, &raw);
  Result<Operator::Handle> op = adopt(cs, raw, "xnn_create_resize_bilinear2d_nhwc_f32");
  if (!op) return op.error();
  const auto h = static_cast<size_t>(input.shape[1]), w = static_cast<size_t>(input.shape[2]);
  if (Status s = check_status(xnn_setup_resize_bilinear2d_nhwc_f32(op->get(), static_cast<size_t>(input.shape[0]), h, w,
                                                                   2 * h, 2 * w, input.as<const float>(),
                                                                   output.as<float>(), pool.get()),
                              "xnn_setup_resize_bilinear2d_nhwc_f32");
      !s)
    return s.error();
  return Operator(pool, std::move(*op));
}

}  // namespace dfgap::engine::ops::xnn
