#pragma once
// Counts heap allocations (malloc, calloc, realloc, so operator new and every C library too) in
// a window, for tests that prove a path allocates nothing. It defines malloc itself: include it
// in exactly one file of a test binary, never in a library. Under AddressSanitizer (which owns
// malloc) nothing is interposed and kAvailable is false: callers skip their checks.
#include <atomic>
#include <cstddef>

#if defined(__SANITIZE_ADDRESS__)
#define DFGAP_MALLOC_COUNTER 0
#else
#define DFGAP_MALLOC_COUNTER 1
#endif

extern "C" void* __libc_malloc(size_t);
extern "C" void* __libc_calloc(size_t, size_t);
extern "C" void* __libc_realloc(void*, size_t);

namespace dfgap::malloc_counter {
inline constexpr bool kAvailable = DFGAP_MALLOC_COUNTER;
inline std::atomic<bool> counting{false};
inline std::atomic<long> allocations{0};
inline void count() {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1, std::memory_order_relaxed);
}
// Allocations (from any thread) while f runs.
template <class F>
long allocations_in(F&& f) {
  allocations = 0;
  counting = true;
  f();
  counting = false;
  return allocations.load();
}
}  // namespace dfgap::malloc_counter

#if DFGAP_MALLOC_COUNTER
extern "C" void* malloc(size_t n) {
  dfgap::malloc_counter::count();
  return __libc_malloc(n);
}
extern "C" void* calloc(size_t n, size_t size) {
  dfgap::malloc_counter::count();
  return __libc_calloc(n, size);
}
extern "C" void* realloc(void* p, size_t n) {
  dfgap::malloc_counter::count();
  return __libc_realloc(p, n);
}
#endif
