#pragma once
// For the no-allocation tests: allocation_counter.cc replaces glibc's malloc family (malloc,
// calloc, realloc, free, posix_memalign, aligned_alloc, memalign) with counting wrappers around
// glibc's own __libc_* entry points. Compiled into a test executable (not a library, so that the
// definitions are always linked), they interpose for every shared library: XNNPACK's and
// pthreadpool's allocations and operator new (libstdc++ calls malloc) are counted on every
// thread, workers included. Counted: each call while counting is on (frees too: a free in the
// loop means an allocation somewhere). Not counted: mmap / brk called directly, stack use.
// Under AddressSanitizer the hooks are compiled out (ASan owns malloc): counting_allocations()
// is then false and the tests skip.
#include <atomic>

namespace dfgap::engine::testing {

#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kCountingAllocations = false;
#else
inline constexpr bool kCountingAllocations = true;
#endif

extern std::atomic<bool> g_counting_allocations;
extern std::atomic<long> g_allocation_calls;

// The number of malloc-family calls on any thread while body() runs.
long count_allocations(const auto& body) {
  g_allocation_calls = 0;
  g_counting_allocations = true;
  body();
  g_counting_allocations = false;
  return g_allocation_calls.load();
}

}  // namespace dfgap::engine::testing
