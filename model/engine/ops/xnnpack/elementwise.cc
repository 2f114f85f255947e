#include "model/engine/ops/xnnpack/elementwise.h"

#include <array>
#include <limits>

namespace dfgap::engine::ops::xnn {

namespace {
using BinaryCreate = xnn_status (*)(float, float, uint32_t, xnn_operator_t*);
using BinarySetup = xnn_status (*)(xnn_operator_t, size_t, const size_t*, size_t, const size_t*, const float*,
                             const float*, float*, pthreadpool_t);

Result<Operator> binary(const ThreadPool& pool, const Tensor& a, const Tensor& b, const Tensor& output,
                        const char* what, BinaryCreate create, BinarySetup setup, const char* create_name,
                        const char* setup_name) {
  if (Status s = check_binary(a, b, output, what); !s) return s.error();
  if (a.shape.rank > XNN_MAX_TENSOR_DIMS) return Error{std::string(what) + ": rank above XNN_MAX_TENSOR_DIMS"};
  std::array<size_t, kMaxRank> sa{}, sb{};
  for (int i = 0; i < a.shape.rank; ++i) sa[static_cast<size_t>(i)] = static_cast<size_t>(a.shape[i]);
  for (int i = 0; i < b.shape.rank; ++i) sb[static_cast<size_t>(i)] = static_cast<size_t>(b.shape[i]);
  xnn_operator_t raw = nullptr;
  const xnn_status cs = create(-std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(), 0, &raw);
  return set_up_operator(pool, cs, raw, create_name, setup_name, [&](xnn_operator_t op) {
    return setup(op, static_cast<size_t>(a.shape.rank), sa.data(), static_cast<size_t>(b.shape.rank), sb.data(),
                 a.as<const float>(), b.as<const float>(), output.as<float>(), pool.get());
  });
}

// Copies rows of `channels` floats from a dense input into an output of pixel stride `stride`.
Result<Operator::Handle> strided_copy(const ThreadPool& pool, size_t rows, size_t channels, size_t stride,
                                      const void* input, void* output) {
  xnn_operator_t raw = nullptr;
  const xnn_status cs = xnn_create_copy_nc_x32(channels, channels, stride, 0, &raw);
  return set_up(cs, raw, "xnn_create_copy_nc_x32", "xnn_setup_copy_nc_x32", [&](xnn_operator_t op) {
    return xnn_setup_copy_nc_x32(op, rows, input, output, pool.get());
  });
}
}  // namespace

Result<Operator> add_f32(const ThreadPool& pool, const Tensor& a, const Tensor& b, const Tensor& output) {
  return binary(pool, a, b, output, "add", xnn_create_add_nd_f32, xnn_setup_add_nd_f32,
                "xnn_create_add_nd_f32", "xnn_setup_add_nd_f32");
}

Result<Operator> multiply_f32(const ThreadPool& pool, const Tensor& a, const Tensor& b,
                              const Tensor& output) {
  return binary(pool, a, b, output, "multiply", xnn_create_multiply_nd_f32, xnn_setup_multiply_nd_f32,
                "xnn_create_multiply_nd_f32", "xnn_setup_multiply_nd_f32");
}

Result<Operator> concat_channels_f32(const ThreadPool& pool, const Tensor& a, const Tensor& b,
                                     const Tensor& output) {
  if (Status s = check_concat(a, b, output); !s) return s.error();
  const int last = a.shape.rank - 1;
  const auto ca = static_cast<size_t>(a.shape[last]), cb = static_cast<size_t>(b.shape[last]);
  const size_t rows = static_cast<size_t>(a.shape.elements()) / ca;
  Result<Operator::Handle> first = strided_copy(pool, rows, ca, ca + cb, a.data, output.data);
  if (!first) return first.error();
  Result<Operator::Handle> second = strided_copy(pool, rows, cb, ca + cb, b.data, output.as<float>() + ca);
  if (!second) return second.error();
  return Operator(pool, std::move(*first), std::move(*second));
}

}  // namespace dfgap::engine::ops::xnn
