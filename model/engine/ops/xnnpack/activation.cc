#include "model/engine/ops/xnnpack/activation.h"

#include <limits>

#include "model/engine/ops/check.h"

namespace dfgap::engine::ops::xnn {

namespace {
// Rows of the last dim: every activation here is XNNPACK's "nc" form over [rows, C].
struct Rows {
  size_t rows, channels;
};
Result<Rows> rows_of(const Tensor& input, const Tensor& output, const char* what) {
  if (Status s = check_tensor(input, DType::kF32, -1, what); !s) return s.error();
  if (Status s = check_tensor(output, DType::kF32, -1, what); !s) return s.error();
  if (Status s = check_shape(output, input.shape, what); !s) return s.error();
  if (input.shape.rank < 1) return Error{std::string(what) + ": rank 0"};
  const auto c = static_cast<size_t>(input.shape[input.shape.rank - 1]);
  return Rows{static_cast<size_t>(input.shape.elements()) / c, c};
}

using Setup = xnn_status (*)(xnn_operator_t, size_t, const float*, float*, pthreadpool_t);

Result<Operator> finish(const ThreadPool& pool, xnn_status cs, xnn_operator_t raw, const char* create_name,
                        Setup setup, const char* setup_name, size_t rows, const Tensor& input,
                        const Tensor& output) {
  Result<Operator::Handle> op = adopt(cs, raw, create_name);
  if (!op) return op.error();
  if (Status s = check_status(setup(op->get(), rows, input.as<const float>(), output.as<float>(), pool.get()),
                              setup_name);
      !s)
    return s.error();
  return Operator(pool, std::move(*op));
}
}  // namespace

Result<Operator> sigmoid_f32(const ThreadPool& pool, const Tensor& input, const Tensor& output) {
  Result<Rows> r = rows_of(input, output, "sigmoid");
  if (!r) return r.error();
  xnn_operator_t raw = nullptr;
  const xnn_status cs = xnn_create_sigmoid_nc_f32(r->channels, r->channels, r->channels, 0, &raw);
  return finish(pool, cs, raw, "xnn_create_sigmoid_nc_f32", xnn_setup_sigmoid_nc_f32,
                "xnn_setup_sigmoid_nc_f32", r->rows, input, output);
}

Result<Operator> relu_f32(const ThreadPool& pool, const Tensor& input, const Tensor& output) {
  Result<Rows> r = rows_of(input, output, "relu");
  if (!r) return r.error();
  xnn_operator_t raw = nullptr;
  const xnn_status cs = xnn_create_clamp_nc_f32(r->channels, r->channels, r->channels, 0.0f,
                                                std::numeric_limits<float>::infinity(), 0, &raw);
  return finish(pool, cs, raw, "xnn_create_clamp_nc_f32", xnn_setup_clamp_nc_f32, "xnn_setup_clamp_nc_f32",
                r->rows, input, output);
}

Result<Operator> softmax_f32(const ThreadPool& pool, const Tensor& input, const Tensor& output) {
  Result<Rows> r = rows_of(input, output, "softmax");
  if (!r) return r.error();
  xnn_operator_t raw = nullptr;
  const xnn_status cs = xnn_create_softmax_nc_f32(r->channels, r->channels, r->channels, 0, &raw);
  return finish(pool, cs, raw, "xnn_create_softmax_nc_f32", xnn_setup_softmax_nc_f32,
                "xnn_setup_softmax_nc_f32", r->rows, input, output);
}

}  // namespace dfgap::engine::ops::xnn
