// Heap-allocation counter for tests: replaces the global operator new and delete with versions
// that count every allocation. Include this header in exactly one translation unit of a test
// executable, then compare allocation_count() before and after the code under test.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace forcecap::testing {

// Number of global operator new calls since the program started.
inline std::atomic<long>& allocation_counter() {
  static std::atomic<long> count{0};
  return count;
}

// Current count of global heap allocations.
inline long allocation_count() { return allocation_counter().load(std::memory_order_relaxed); }

}  // namespace forcecap::testing

namespace forcecap::testing::detail {

inline void* counted_alloc(std::size_t n) {
  allocation_counter().fetch_add(1, std::memory_order_relaxed);
  void* p = std::malloc(n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}

inline void* counted_aligned_alloc(std::size_t n, std::align_val_t al) {
  allocation_counter().fetch_add(1, std::memory_order_relaxed);
  const std::size_t a = static_cast<std::size_t>(al);
  // aligned_alloc needs a size that is a multiple of the alignment
  const std::size_t size = ((n == 0 ? 1 : n) + a - 1) / a * a;
  void* p = std::aligned_alloc(a, size);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}

}  // namespace forcecap::testing::detail

void* operator new(std::size_t n) { return forcecap::testing::detail::counted_alloc(n); }
void* operator new[](std::size_t n) { return forcecap::testing::detail::counted_alloc(n); }
void* operator new(std::size_t n, std::align_val_t al) {
  return forcecap::testing::detail::counted_aligned_alloc(n, al);
}
void* operator new[](std::size_t n, std::align_val_t al) {
  return forcecap::testing::detail::counted_aligned_alloc(n, al);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
// the nothrow forms (std::stable_sort's temporary buffer uses them) must pair with the delete above
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return forcecap::testing::detail::counted_alloc(n);
  } catch (const std::bad_alloc&) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return forcecap::testing::detail::counted_alloc(n);
  } catch (const std::bad_alloc&) {
    return nullptr;
  }
}
void* operator new(std::size_t n, std::align_val_t al, const std::nothrow_t&) noexcept {
  try {
    return forcecap::testing::detail::counted_aligned_alloc(n, al);
  } catch (const std::bad_alloc&) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, std::align_val_t al, const std::nothrow_t&) noexcept {
  try {
    return forcecap::testing::detail::counted_aligned_alloc(n, al);
  } catch (const std::bad_alloc&) {
    return nullptr;
  }
}
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
