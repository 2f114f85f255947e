#include "model/engine/ops/xnnpack/pool.h"

#include <limits>

namespace dfgap::engine::ops::xnn {

namespace {
constexpr float kInf = std::numeric_limits<float>::infinity();
using Setup = xnn_status (*)(xnn_operator_t, size_t, size_t, size_t, const float*, float*, pthreadpool_t);

Result<Operator> setup_pool(const ThreadPool& pool, xnn_status cs, xnn_operator_t raw, const char* create_name,
                            Setup setup, const char* setup_name, const Tensor& input, const Tensor& output) {
  Result<Operator::Handle> op = adopt(cs, raw, create_name);
  if (!op) return op.error();
  if (Status s = check_status(setup(op->get(), static_cast<size_t>(input.shape[0]), static_cast<size_t>(input.shape[1]),
                                    static_cast<size_t>(input.shape[2]), input.as<const float>(),
                                    output.as<float>(), pool.get()),
                              setup_name);
      !s)
    return s.error();
  return Operator(pool, std::move(*op));
}
}  // namespace

Result<Operator> max_pool2d_f32(const ThreadPool& pool, const Pool2dParams& p, const Tensor& input,
                                const Tensor& output) {
  if (Status s = check_pool2d(p, input, output); !s) return s.error();
  const auto k = static_cast<uint32_t>(p.kernel), st = static_cast<uint32_t>(p.stride);
  const auto c = static_cast<size_t>(input.shape[3]);
  xnn_operator_t raw = nullptr;
  const xnn_status cs = xnn_create_max_pooling2d_nhwc_f32(0, 0, 0, 0, k, k, st, st, 1, 1, c, c, c, -kInf, kInf, 0, &raw);
  return setup_pool(pool, cs, raw, "xnn_create_max_pooling2d_nhwc_f32", xnn_setup_max_pooling2d_nhwc_f32,
                    "xnn_setup_max_pooling2d_nhwc_f32", input, output);
}

Result<Operator> avg_pool2d_f32(const ThreadPool& pool, const Pool2dParams& p, const Tensor& input,
                                const Tensor& output) {
  if (Status s = check_pool2d(p, input, output); !s) return s.error();
  const auto k = static_cast<uint32_t>(p.kernel), st = static_cast<uint32_t>(p.stride);
  const auto c = static_cast<size_t>(input.shape[3]);
  xnn_operator_t raw = nullptr;
  const xnn_status cs = xnn_create_average_pooling2d_nhwc_f32(0, 0, 0, 0, k, k, st, st, c, c, c, -kInf, kInf, 0, &raw);
  return setup_pool(pool, cs, raw, "xnn_create_average_pooling2d_nhwc_f32", xnn_setup_average_pooling2d_nhwc_f32,
                    "xnn_setup_average_pooling2d_nhwc_f32", input, output);
}

}  // namespace dfgap::engine::ops::xnn
