// Test helper: count heap allocations (operator new and malloc both end in malloc on glibc), to
// prove that hot paths allocate nothing after warm-up. Include it in exactly one file of a test
// executable: it defines malloc (or, under AddressSanitizer, installs an allocation hook).
#pragma once
#include <atomic>
#include <cstddef>

static std::atomic<long> g_mallocs{0};
static std::atomic<bool> g_counting{false};

#if defined(__SANITIZE_ADDRESS__)
// The sanitizer owns malloc (a second definition would run before it is initialised): count
// through its hook, which sees every allocation, operator new's included. (Declared here: GCC
// ships no allocator_interface.h, its libasan has the function.)
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, size_t),
                                                         void (*free_hook)(const volatile void*));
static void count_allocation(const volatile void*, size_t) {
  if (g_counting.load(std::memory_order_relaxed)) g_mallocs.fetch_add(1, std::memory_order_relaxed);
}
static void ignore_free(const volatile void*) {}
static const int g_hooks = __sanitizer_install_malloc_and_free_hooks(count_allocation, ignore_free);
#else
extern "C" void* __libc_malloc(size_t);
extern "C" void* malloc(size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
#endif
