#pragma once
// Counts heap calls (malloc, calloc, realloc, free and the aligned allocators, so operator new
// and every C library too, on every thread but those marked exempt) in a window, for tests that prove a path allocates
// nothing. A free counts too: in a loop it means an allocation somewhere. Not counted: mmap or
// brk called directly, and the stack. It defines malloc itself: include it
// in exactly one file of a test binary, never in a library. Under Address- or ThreadSanitizer (which own
// malloc) nothing is interposed and kAvailable is false: callers skip their checks.
#include <atomic>
#include <cstddef>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define DFGAP_MALLOC_COUNTER 0
#else
#define DFGAP_MALLOC_COUNTER 1
#endif

extern "C" void* __libc_malloc(size_t);
extern "C" void* __libc_calloc(size_t, size_t);
extern "C" void* __libc_realloc(void*, size_t);
extern "C" void* __libc_memalign(size_t, size_t);
extern "C" void __libc_free(void*);

namespace dfgap::malloc_counter {
inline constexpr bool kAvailable = DFGAP_MALLOC_COUNTER;
inline std::atomic<bool> counting{false};
inline std::atomic<long> allocations{0};
// Set on a thread whose heap calls are not the code under test's (a status page's HTTP threads
// beside the frame loop, a test's own client): they are not counted.
inline thread_local bool exempt = false;
inline void count() {
  if (counting.load(std::memory_order_relaxed) && !exempt) allocations.fetch_add(1, std::memory_order_relaxed);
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
extern "C" void* malloc(size_t n) noexcept {
  dfgap::malloc_counter::count();
  return __libc_malloc(n);
}
extern "C" void* calloc(size_t n, size_t size) noexcept {
  dfgap::malloc_counter::count();
  return __libc_calloc(n, size);
}
extern "C" void* realloc(void* p, size_t n) noexcept {
  dfgap::malloc_counter::count();
  return __libc_realloc(p, n);
}
extern "C" void free(void* p) noexcept {
  if (p) dfgap::malloc_counter::count();
  __libc_free(p);
}
// XNNPACK allocates its packed weights and workspaces 64-byte aligned through these.
extern "C" void* memalign(size_t alignment, size_t n) noexcept {
  dfgap::malloc_counter::count();
  return __libc_memalign(alignment, n);
}
extern "C" void* aligned_alloc(size_t alignment, size_t n) noexcept {
  dfgap::malloc_counter::count();
  return __libc_memalign(alignment, n);
}
extern "C" int posix_memalign(void** out, size_t alignment, size_t n) noexcept {
  dfgap::malloc_counter::count();
  void* p = __libc_memalign(alignment, n);
  if (!p) return 12;  // ENOMEM
  *out = p;
  return 0;
}
#endif
