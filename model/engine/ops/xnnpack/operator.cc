#include "model/engine/ops/xnnpack/operator.h"

namespace dfgap::engine::ops::xnn {

static const char* status_name(xnn_status s) {
  switch (s) {
    case xnn_status_success: return "success";
    case xnn_status_uninitialized: return "uninitialized (xnn_initialize not called)";
    case xnn_status_invalid_parameter: return "invalid_parameter";
    case xnn_status_invalid_state: return "invalid_state";
    case xnn_status_unsupported_parameter: return "unsupported_parameter";
    case xnn_status_unsupported_hardware: return "unsupported_hardware";
    case xnn_status_out_of_memory: return "out_of_memory";
  }
  return "unknown status";
}

Status check_status(xnn_status s, const char* call) {
  if (s == xnn_status_success) return Status::Ok();
  return Error{std::string(call) + ": " + status_name(s)};
}

Result<Operator::Handle> adopt(xnn_status s, xnn_operator_t raw, const char* call) {
  Operator::Handle h(raw);
  if (Status st = check_status(s, call); !st) return st.error();
  if (!h) return Error{std::string(call) + ": returned no operator"};
  return h;
}

Status Operator::run() const {
  for (const Handle& op : ops_)
    if (op) {
      const xnn_status s = xnn_run_operator(op.get(), pool_->get());
      if (s != xnn_status_success) return check_status(s, "xnn_run_operator");
    }
  return Status::Ok();
}

}  // namespace dfgap::engine::ops::xnn
