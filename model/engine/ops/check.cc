#include "model/engine/ops/check.h"

namespace dfgap::engine::ops {

std::string shape_string(const Shape& s) {
  std::string out = "[";
  for (int i = 0; i < s.rank; ++i) out += (i ? ", " : "") + std::to_string(s[i]);
  return out + "]";
}

static const char* dtype_name(DType t) {
  switch (t) {
    case DType::kF32: return "f32";
    case DType::kF16: return "f16";
    case DType::kI8: return "i8";
    case DType::kU8: return "u8";
    case DType::kI32: return "i32";
  }
  return "?";
}

Status check_tensor(const Tensor& t, DType dtype, int rank, const char* what) {
  if (t.data == nullptr) return Error{std::string(what) + ": no data"};
  if (t.dtype != dtype)
    return Error{std::string(what) + ": dtype " + dtype_name(t.dtype) + ", want " + dtype_name(dtype)};
  if (rank >= 0 && t.shape.rank != rank)
    return Error{std::string(what) + ": shape " + shape_string(t.shape) + ", want rank " +
                 std::to_string(rank)};
  for (int i = 0; i < t.shape.rank; ++i)
    if (t.shape[i] <= 0) return Error{std::string(what) + ": empty shape " + shape_string(t.shape)};
  return Status::Ok();
}

Status check_shape(const Tensor& t, const Shape& want, const char* what) {
  if (t.shape == want) return Status::Ok();
  return Error{std::string(what) + ": shape " + shape_string(t.shape) + ", want " + shape_string(want)};
}

}  // namespace dfgap::engine::ops
