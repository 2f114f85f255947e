#pragma once
// An engine step backed by XNNPACK: one or two xnn operators created and set up once at init
// with the fixed arena addresses of their input and output, then run every frame on the pool
// they were set up for (setup splits the work by that pool's thread count). Owns its operators
// (deleted with it); borrows the pool, which must outlive it.
#include <array>
#include <memory>
#include <string>

#include <xnnpack.h>

#include "common/result.h"
#include "model/engine/ops/xnnpack/thread_pool.h"

namespace dfgap::engine::ops::xnn {

// XNNPACK's kernels may read (never write) this many bytes past the end of any input view: the
// arena must leave them readable after every tensor an XNNPACK operator reads.
inline constexpr size_t kReadPadBytes = XNN_EXTRA_BYTES;

// "xnn_create_convolution2d_nhwc_f32: invalid_parameter" when s is not success.
Status check_status(xnn_status s, const char* call);

class Operator {
 public:
  struct Delete {
    void operator()(xnn_operator_t op) const { xnn_delete_operator(op); }
  };
  using Handle = std::unique_ptr<xnn_operator, Delete>;

  Operator(const ThreadPool& pool, Handle first, Handle second = nullptr)
      : pool_(&pool), ops_{std::move(first), std::move(second)} {}

  // The per-frame call: no allocation, no throw; an error only if XNNPACK refuses to run.
  Status run() const;

 private:
  const ThreadPool* pool_;
  std::array<Handle, 2> ops_;
};

// Wraps the out-parameter of an xnn_create_* call: create(&raw) then adopt.
Result<Operator::Handle> adopt(xnn_status s, xnn_operator_t raw, const char* call);

// Adopts what an xnn_create_* call returned, runs `setup(op)` (its xnn_setup_* call with the
// arena pointers) and returns the handle; every factory ends here.
template <class Setup>
Result<Operator::Handle> set_up(xnn_status created, xnn_operator_t raw, const char* create_name,
                                const char* setup_name, Setup&& setup) {
  Result<Operator::Handle> op = adopt(created, raw, create_name);
  if (!op) return op;
  if (Status s = check_status(setup(op->get()), setup_name); !s) return s.error();
  return op;
}

template <class Setup>
Result<Operator> set_up_operator(const ThreadPool& pool, xnn_status created, xnn_operator_t raw,
                                 const char* create_name, const char* setup_name, Setup&& setup) {
  Result<Operator::Handle> op = set_up(created, raw, create_name, setup_name, setup);
  if (!op) return op.error();
  return Operator(pool, std::move(*op));
}

}  // namespace dfgap::engine::ops::xnn
