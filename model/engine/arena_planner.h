#pragma once
// The activation arena's plan, made once at load from every intermediate tensor's size and
// lifetime (the ops that first and last touch it), in the manner of TFLite Micro's
// GreedyMemoryPlanner: largest buffer first, each at the lowest 64-byte aligned offset where it
// overlaps no already placed buffer that is alive at the same time. The loop then only indexes
// into one block; nothing is allocated or freed per frame.
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "common/result.h"

namespace dfgap::engine {

struct BufferRequest {
  std::string name;
  size_t bytes = 0;
  int first_op = 0;  // the op that writes it
  int last_op = 0;   // the last op that reads it (inclusive)
};

struct ArenaPlan {
  std::vector<size_t> offsets;  // per request, in request order; multiples of 64
  std::vector<size_t> bytes;    // the requested sizes
  size_t arena_bytes = 0;       // a multiple of 64
  // The most bytes (each buffer rounded up to 64) alive at one op: what any plan needs at least.
  size_t peak_bytes = 0;
};

// Errors: a lifetime that is negative or ends before it starts; sizes whose sum overflows.
Result<ArenaPlan> plan_arena(std::span<const BufferRequest> buffers);

// One line of totals (arena, weights, peak), then per buffer by offset: offset, bytes, ops, name.
std::string plan_report(std::span<const BufferRequest> buffers, const ArenaPlan& plan, size_t weight_bytes);

}  // namespace dfgap::engine
