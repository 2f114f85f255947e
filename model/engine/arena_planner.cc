#include "model/engine/arena_planner.h"

#include <algorithm>
#include <cstdio>
#include <numeric>

#include "model/engine/aligned_block.h"

namespace dfgap::engine {

static bool alive_together(const BufferRequest& a, const BufferRequest& b) {
  return a.first_op <= b.last_op && b.first_op <= a.last_op;
}

Result<ArenaPlan> plan_arena(std::span<const BufferRequest> buffers) {
  const size_t n = buffers.size();
  std::vector<size_t> aligned(n);
  size_t total = 0;  // every buffer end-to-end: no offset exceeds it, so no sum below overflows
  for (size_t i = 0; i < n; ++i) {
    const BufferRequest& b = buffers[i];
    if (b.first_op < 0 || b.last_op < b.first_op)
      return Error{"arena plan: buffer '" + b.name + "' lives from op " + std::to_string(b.first_op) + " to op " +
                   std::to_string(b.last_op)};
    if (b.bytes > SIZE_MAX - kTensorAlignment || __builtin_add_overflow(total, align_up(b.bytes), &total))
      return Error{"arena plan: buffer '" + b.name + "' (" + std::to_string(b.bytes) + " bytes) overflows the arena"};
    aligned[i] = align_up(b.bytes);
  }

  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    if (aligned[a] != aligned[b]) return aligned[a] > aligned[b];
    return buffers[a].first_op < buffers[b].first_op;
  });

  ArenaPlan plan;
  plan.offsets.assign(n, 0);
  plan.bytes.resize(n);
  for (size_t i = 0; i < n; ++i) plan.bytes[i] = buffers[i].bytes;
  std::vector<size_t> placed;   // indices, in placement order
  std::vector<size_t> in_time;  // those alive together with the current one, by offset
  for (size_t i : order) {
    if (aligned[i] == 0) continue;  // takes no bytes, overlaps nothing
    in_time.clear();
    for (size_t p : placed)
      if (alive_together(buffers[i], buffers[p])) in_time.push_back(p);
    std::sort(in_time.begin(), in_time.end(), [&](size_t a, size_t b) { return plan.offsets[a] < plan.offsets[b]; });
    size_t at = 0;  // the first gap between those that holds it
    for (size_t p : in_time) {
      if (at + aligned[i] <= plan.offsets[p]) break;
      at = std::max(at, plan.offsets[p] + aligned[p]);
    }
    plan.offsets[i] = at;
    plan.arena_bytes = std::max(plan.arena_bytes, at + aligned[i]);
    placed.push_back(i);
  }

  // Peak: a sweep over lifetime starts and ends (an end frees after its op).
  std::vector<std::pair<long long, long long>> events;  // (op, +bytes at first, -bytes after last)
  for (size_t i = 0; i < n; ++i) {
    if (aligned[i] == 0) continue;
    events.push_back({buffers[i].first_op, static_cast<long long>(aligned[i])});
    events.push_back({static_cast<long long>(buffers[i].last_op) + 1, -static_cast<long long>(aligned[i])});
  }
  std::sort(events.begin(), events.end());  // at one op, frees (negative) come before allocations
  long long live = 0;
  for (const auto& [op, delta] : events) {
    live += delta;
    plan.peak_bytes = std::max(plan.peak_bytes, static_cast<size_t>(live));
  }
  return plan;
}

std::string plan_report(std::span<const BufferRequest> buffers, const ArenaPlan& plan, size_t weight_bytes) {
  char line[512];
  std::snprintf(line, sizeof line, "arena %zu bytes, weights %zu bytes, peak %zu bytes live at one op (%zu buffers)\n",
                plan.arena_bytes, weight_bytes, plan.peak_bytes, buffers.size());
  std::string out = line;
  std::snprintf(line, sizeof line, "%12s %12s %15s  %s\n", "offset", "bytes", "ops", "buffer");
  out += line;
  std::vector<size_t> by_offset(buffers.size());
  std::iota(by_offset.begin(), by_offset.end(), size_t{0});
  std::stable_sort(by_offset.begin(), by_offset.end(),
                   [&](size_t a, size_t b) { return plan.offsets[a] < plan.offsets[b]; });
  for (size_t i : by_offset) {
    char ops[48];
    std::snprintf(ops, sizeof ops, "[%d, %d]", buffers[i].first_op, buffers[i].last_op);
    std::snprintf(line, sizeof line, "%12zu %12zu %15s  %s\n", plan.offsets[i], buffers[i].bytes, ops,
                  buffers[i].name.c_str());
    out += line;
  }
  return out;
}

}  // namespace dfgap::engine
