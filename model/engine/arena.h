#pragma once
// The activation arena: one 64-byte aligned block, allocated once from a plan, handing out
// tensor views at the planned offsets. Views are made at setup (the graph builder asks for one
// per intermediate tensor); the loop only uses them.
#include <cstddef>

#include "common/result.h"
#include "model/engine/aligned_block.h"
#include "model/engine/arena_planner.h"
#include "model/engine/tensor.h"

namespace dfgap::engine {

class Arena {
 public:
  static Result<Arena> create(const ArenaPlan& plan);

  // Buffer `buffer` of the plan as a tensor; refused when the shape needs more bytes than were
  // planned for it (a graph-building mistake, caught before the first frame).
  Result<Tensor> view(size_t buffer, DType dtype, const Shape& shape) const;
  std::byte* data() const { return block_.data(); }
  size_t bytes() const { return block_.bytes(); }

 private:
  AlignedBlock block_;
  ArenaPlan plan_;
};

}  // namespace dfgap::engine
