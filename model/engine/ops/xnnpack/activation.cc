#include "model/engine/ops/xnnpack/activation.h"

#include <limits>

#include "model/engine/ops/check.h"

namespace dfgap::engine::ops::xnn {

namespace {
// Every activation here is XNNPACK's "nc" form over [rows, C] of the last dim.
using RowwiseSetup = xnn_status (*)(xnn_operator_t, size_t, const float*, float*, pthreadpool_t);

template <class Create>
Result<Operator> rowwise(const ThreadPool& pool, const Tensor& input, const Tensor& output, const char* what,
                         const char* create_name, const char* setup_name, RowwiseSetup setup, Create&& create) {
  if (Status s = check_tensor(input, DType::kF32, -1, what); !s) return s.error();
  if (Status s = check_tensor(output, DType::kF32, -1, what); !s) return s.error();
  if (Status s = check_shape(output, input.shape, what); !s) return s.error();
  if (input.shape.rank < 1) return Error{std::string(what) + ": rank 0"};
  const auto c = static_cast<size_t>(input.shape[input.shape.rank - 1]);
  const size_t rows = static_cast<size_t>(input.shape.elements()) / c;
  xnn_operator_t raw = nullptr;
  const xnn_status cs = create(c, &raw);
  return set_up_operator(pool, cs, raw, create_name, setup_name, [&](xnn_operator_t op) {
    return setup(op, rows, input.as<const float>(), output.as<float>(), pool.get());
  });
}
}  // namespace

Result<Operator> sigmoid_f32(const ThreadPool& pool, const Tensor& input, const Tensor& output) {
  return rowwise(pool, input, output, "sigmoid", "xnn_create_sigmoid_nc_f32", "xnn_setup_sigmoid_nc_f32",
                 xnn_setup_sigmoid_nc_f32,
                 [](size_t c, xnn_operator_t* raw) { return xnn_create_sigmoid_nc_f32(c, c, c, 0, raw); });
}

Result<Operator> relu_f32(const ThreadPool& pool, const Tensor& input, const Tensor& output) {
  return rowwise(pool, input, output, "relu", "xnn_create_clamp_nc_f32", "xnn_setup_clamp_nc_f32",
                 xnn_setup_clamp_nc_f32, [](size_t c, xnn_operator_t* raw) {
                   return xnn_create_clamp_nc_f32(c, c, c, 0.0f, std::numeric_limits<float>::infinity(), 0, raw);
                 });
}

Result<Operator> softmax_f32(const ThreadPool& pool, const Tensor& input, const Tensor& output) {
  return rowwise(pool, input, output, "softmax", "xnn_create_softmax_nc_f32", "xnn_setup_softmax_nc_f32",
                 xnn_setup_softmax_nc_f32,
                 [](size_t c, xnn_operator_t* raw) { return xnn_create_softmax_nc_f32(c, c, c, 0, raw); });
}

}  // namespace dfgap::engine::ops::xnn
