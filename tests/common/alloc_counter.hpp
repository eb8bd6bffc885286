// Test helper: count heap allocations (operator new and malloc both end in malloc on glibc), to
// prove that hot paths allocate nothing after warm-up. Include it in exactly one file of a test
// executable: it defines malloc.
#pragma once
#include <atomic>
#include <cstddef>

static std::atomic<long> g_mallocs{0};
static std::atomic<bool> g_counting{false};
extern "C" void* __libc_malloc(size_t);
extern "C" void* malloc(size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
