#include "model/engine/ops/xnnpack/pool.h"

#include <limits>

namespace dfgap::engine::ops::xnn {

namespace {
constexpr float kInf = std::numeric_limits<float>::infinity();
using PoolingSetup = xnn_status (*)(xnn_operator_t, size_t, size_t, size_t, const float*, float*, pthreadpool_t);

// create(kernel, stride, channels, &raw) is the xnn_create_* call with no padding.
template <class Create>
Result<Operator> pooling(const ThreadPool& pool, const Pool2dParams& p, const Tensor& input, const Tensor& output,
                         const char* create_name, const char* setup_name, PoolingSetup setup, Create&& create) {
  if (Status s = check_pool2d(p, input, output); !s) return s.error();
  xnn_operator_t raw = nullptr;
  const xnn_status cs = create(static_cast<uint32_t>(p.kernel), static_cast<uint32_t>(p.stride),
                               static_cast<size_t>(input.shape[3]), &raw);
  return set_up_operator(pool, cs, raw, create_name, setup_name, [&](xnn_operator_t op) {
    return setup(op, static_cast<size_t>(input.shape[0]), static_cast<size_t>(input.shape[1]),
                 static_cast<size_t>(input.shape[2]), input.as<const float>(), output.as<float>(), pool.get());
  });
}
}  // namespace

Result<Operator> max_pool2d_f32(const ThreadPool& pool, const Pool2dParams& p, const Tensor& input,
                                const Tensor& output) {
  return pooling(pool, p, input, output, "xnn_create_max_pooling2d_nhwc_f32", "xnn_setup_max_pooling2d_nhwc_f32",
                 xnn_setup_max_pooling2d_nhwc_f32, [](uint32_t k, uint32_t s, size_t c, xnn_operator_t* raw) {
                   return xnn_create_max_pooling2d_nhwc_f32(0, 0, 0, 0, k, k, s, s, 1, 1, c, c, c, -kInf, kInf, 0, raw);
                 });
}

Result<Operator> avg_pool2d_f32(const ThreadPool& pool, const Pool2dParams& p, const Tensor& input,
                                const Tensor& output) {
  return pooling(pool, p, input, output, "xnn_create_average_pooling2d_nhwc_f32",
                 "xnn_setup_average_pooling2d_nhwc_f32", xnn_setup_average_pooling2d_nhwc_f32,
                 [](uint32_t k, uint32_t s, size_t c, xnn_operator_t* raw) {
                   return xnn_create_average_pooling2d_nhwc_f32(0, 0, 0, 0, k, k, s, s, c, c, c, -kInf, kInf, 0, raw);
                 });
}

}  // namespace dfgap::engine::ops::xnn
