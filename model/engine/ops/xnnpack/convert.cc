#include "model/engine/ops/xnnpack/convert.h"

namespace dfgap::engine::ops::xnn {

namespace {
// Converts run over [rows, C] of the last dim, like the "nc" activations.
size_t channels_of(const Tensor& t) { return static_cast<size_t>(t.shape[t.shape.rank - 1]); }
size_t rows_of(const Tensor& t) { return static_cast<size_t>(t.shape.elements()) / channels_of(t); }
}  // namespace

Result<Operator> quantize_f32(const ThreadPool& pool, const Tensor& input, const Tensor& output) {
  if (Status s = check_convert(input, output, DType::kF32, DType::kI8); !s) return s.error();
  const size_t c = channels_of(input);
  xnn_operator_t raw = nullptr;
  const xnn_status cs = xnn_create_convert_nc_f32_qs8(c, c, c, output.quant.scale,
                                                      static_cast<int8_t>(output.quant.zero_point), -128, 127, 0, &raw);
  return set_up_operator(pool, cs, raw, "xnn_create_convert_nc_f32_qs8", "xnn_setup_convert_nc_f32_qs8",
                         [&](xnn_operator_t op) {
                           return xnn_setup_convert_nc_f32_qs8(op, rows_of(input), input.as<const float>(),
                                                               output.as<int8_t>(), pool.get());
                         });
}

Result<Operator> dequantize_f32(const ThreadPool& pool, const Tensor& input, const Tensor& output) {
  if (Status s = check_convert(input, output, DType::kI8, DType::kF32); !s) return s.error();
  const size_t c = channels_of(input);
  xnn_operator_t raw = nullptr;
  const xnn_status cs = xnn_create_convert_nc_qs8_f32(c, c, c, input.quant.scale,
                                                      static_cast<int8_t>(input.quant.zero_point), 0, &raw);
  return set_up_operator(pool, cs, raw, "xnn_create_convert_nc_qs8_f32", "xnn_setup_convert_nc_qs8_f32",
                         [&](xnn_operator_t op) {
                           return xnn_setup_convert_nc_qs8_f32(op, rows_of(input), input.as<const int8_t>(),
                                                               output.as<float>(), pool.get());
                         });
}

}  // namespace dfgap::engine::ops::xnn
