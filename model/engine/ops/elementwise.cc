#include "model/engine/ops/elementwise.h"

#include <algorithm>

#include "model/engine/ops/check.h"

namespace dfgap::engine::ops {

Status check_binary(const Tensor& a, const Tensor& b, const Tensor& output, const char* what) {
  for (const Tensor* t : {&a, &b, &output})
    if (Status s = check_tensor(*t, DType::kF32, -1, what); !s) return s;
  if (a.shape.rank < 1) return Error{std::string(what) + ": rank 0"};
  if (Status s = check_shape(output, a.shape, what); !s) return s;
  if (b.shape == a.shape || b.shape == Shape{a.shape[a.shape.rank - 1]}) return Status::Ok();
  return Error{std::string(what) + ": second input " + shape_string(b.shape) + " is neither " +
               shape_string(a.shape) + " nor its last dim"};
}

template <class Op>
static Status binary(const Tensor& a, const Tensor& b, const Tensor& output, const char* what, Op op) {
  if (Status s = check_binary(a, b, output, what); !s) return s;
  const int64_t n = a.shape.elements(), nb = b.shape.elements();
  const float *x = a.as<const float>(), *y = b.as<const float>();
  float* z = output.as<float>();
  // row by row over b: a modulo per element keeps the loop from vectorizing
  for (int64_t r = 0; r < n; r += nb)
    for (int64_t j = 0; j < nb; ++j) z[r + j] = op(x[r + j], y[j]);
  return Status::Ok();
}

Status add_ref(const Tensor& a, const Tensor& b, const Tensor& output) {
  return binary(a, b, output, "add", [](float x, float y) { return x + y; });
}

Status multiply_ref(const Tensor& a, const Tensor& b, const Tensor& output) {
  return binary(a, b, output, "multiply", [](float x, float y) { return x * y; });
}

Status check_concat(const Tensor& a, const Tensor& b, const Tensor& output) {
  for (const Tensor* t : {&a, &b, &output})
    if (Status s = check_tensor(*t, DType::kF32, a.shape.rank, "concat"); !s) return s;
  if (a.shape.rank < 1) return Error{"concat: rank 0"};
  const int last = a.shape.rank - 1;
  Shape lead_b = b.shape, want = a.shape;
  lead_b[last] = a.shape[last];
  if (Status s = check_shape(a, lead_b, "concat first input (leading dims of the second)"); !s) return s;
  want[last] = a.shape[last] + b.shape[last];
  return check_shape(output, want, "concat output");
}

Status concat_channels_ref(const Tensor& a, const Tensor& b, const Tensor& output) {
  if (Status s = check_concat(a, b, output); !s) return s;
  const int last = a.shape.rank - 1;
  const int64_t ca = a.shape[last], cb = b.shape[last], rows = a.shape.elements() / ca;
  const float *x = a.as<const float>(), *y = b.as<const float>();
  float* z = output.as<float>();
  for (int64_t r = 0; r < rows; ++r) {
    std::copy(x + r * ca, x + (r + 1) * ca, z + r * (ca + cb));
    std::copy(y + r * cb, y + (r + 1) * cb, z + r * (ca + cb) + ca);
  }
  return Status::Ok();
}

}  // namespace dfgap::engine::ops
