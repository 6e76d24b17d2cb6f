// Heap-allocation counter for tests: compare allocation_count() (and new_count()) before and after
// the code under test. The counting replacements are in alloc_counter.cc, which tests/CMakeLists.txt
// links into every test program of the areas that use this header (one copy per program: the C
// heap and operator new can be replaced only once); a program that includes the header without
// it fails to link (the counts are defined there), so a counter that counted nothing cannot pass.
// What it counts, and how in each build: alloc_counter.cc.
#pragma once

#include <atomic>
#include <cstddef>

#if defined(__SANITIZE_ADDRESS__)
#define FORCECAP_ALLOC_COUNTER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define FORCECAP_ALLOC_COUNTER_ASAN 1
#endif
#endif

namespace forcecap::testing::detail {

// the counts, defined in alloc_counter.cc: a program that includes this header without it does not
// link
extern std::atomic<long> heap_allocations;
extern std::atomic<long> new_calls;

}  // namespace forcecap::testing::detail

namespace forcecap::testing {

// Heap allocations of any kind since the program started: C heap calls and operator new.
inline long allocation_count() { return detail::heap_allocations.load(std::memory_order_relaxed); }

// Global operator new calls since the program started (each is also in allocation_count()). Under
// AddressSanitizer operator new is ASan's own and not counted apart: every heap allocation, an
// upper bound.
inline long new_count() {
#ifdef FORCECAP_ALLOC_COUNTER_ASAN
  return detail::heap_allocations.load(std::memory_order_relaxed);
#else
  return detail::new_calls.load(std::memory_order_relaxed);
#endif
}

}  // namespace forcecap::testing
