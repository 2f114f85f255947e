#pragma once
// The loop's clocks, as plain nanosecond counts that cross threads in atomics and fixed structs.
#include <chrono>
#include <cstdint>

namespace dfgap::edge {

inline int64_t monotonic_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// The wall-clock time (ms since 1970) of a CLOCK_MONOTONIC moment in the recent past.
inline int64_t unix_ms_at(int64_t monotonic) {
  const int64_t wall = std::chrono::duration_cast<std::chrono::nanoseconds>(
                           std::chrono::system_clock::now().time_since_epoch()).count();
  return (wall - (monotonic_ns() - monotonic)) / 1000000;
}

}  // namespace dfgap::edge
