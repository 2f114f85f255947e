#include "model/engine/arena.h"

#include <string>

namespace dfgap::engine {

Result<Arena> Arena::create(const ArenaPlan& plan) {
  Arena a;
  a.block_ = AlignedBlock::allocate(plan.arena_bytes);
  if (plan.arena_bytes > 0 && a.block_.data() == nullptr)
    return Error{"arena: cannot allocate " + std::to_string(plan.arena_bytes) + " bytes"};
  a.plan_ = plan;
  return a;
}

Result<Tensor> Arena::view(size_t buffer, DType dtype, const Shape& shape) const {
  if (buffer >= plan_.offsets.size())
    return Error{"arena: no buffer " + std::to_string(buffer) + " (the plan has " +
                 std::to_string(plan_.offsets.size()) + ")"};
  Tensor t;
  t.dtype = dtype;
  t.shape = shape;
  // Shapes come from the graph's config; their product is checked here, once.
  size_t need = dtype_size(dtype);
  for (int k = 0; k < shape.rank; ++k)
    if (shape[k] < 0 || __builtin_mul_overflow(need, static_cast<size_t>(shape[k]), &need))
      return Error{"arena: buffer " + std::to_string(buffer) + " has an impossible shape"};
  if (need > plan_.bytes[buffer])
    return Error{"arena: buffer " + std::to_string(buffer) + " was planned for " +
                 std::to_string(plan_.bytes[buffer]) + " bytes, the tensor needs " + std::to_string(need)};
  t.data = block_.data() + plan_.offsets[buffer];
  return t;
}

}  // namespace dfgap::engine
