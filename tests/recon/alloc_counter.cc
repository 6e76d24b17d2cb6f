// The counting replacements behind alloc_counter.h, one copy per test program (tests/CMakeLists.txt).
//
// It counts every heap allocation of the process, whatever the route: the global operator new
// (replaced below) and the C heap (malloc, calloc, realloc, reallocarray, aligned_alloc,
// posix_memalign, memalign, valloc, pvalloc), the calls made inside C libraries such as nlopt and
// MuJoCo included.
//   - Ordinary build: the program replaces glibc's malloc family, which glibc supports. Each
//     replacement counts and forwards to glibc's own allocator (__libc_malloc and friends), so every
//     block is still glibc's and glibc's malloc_usable_size stays right for it (it is therefore
//     not replaced).
//   - AddressSanitizer build: the sanitizer owns malloc and a replacement would conflict with it,
//     so an allocation hook counts instead (__sanitizer_install_malloc_and_free_hooks); ASan calls
//     it for every allocation, those behind operator new included. operator new and delete stay
//     ASan's own, so its new/delete mismatch checks keep working in every program that links this
//     file, and new_count() is allocation_count() there (an upper bound: the tests assert 0 of both).
// operator new allocates through malloc, so allocation_count() includes new_count().
#include "tests/recon/alloc_counter.h"

#include <malloc.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <new>

#ifdef FORCECAP_ALLOC_COUNTER_ASAN
#include <sanitizer/allocator_interface.h>
#endif

namespace forcecap::testing::detail {

constinit std::atomic<long> heap_allocations{0};
constinit std::atomic<long> new_calls{0};

inline void count_heap_allocation() { heap_allocations.fetch_add(1, std::memory_order_relaxed); }

}  // namespace forcecap::testing::detail

#ifdef FORCECAP_ALLOC_COUNTER_ASAN

namespace forcecap::testing::detail {

inline void on_sanitizer_malloc(const volatile void*, std::size_t) { count_heap_allocation(); }
inline void on_sanitizer_free(const volatile void*) {}

// installed before main; a counter that silently counted nothing would pass every test
inline int install_sanitizer_hooks() {
  const int installed =
      __sanitizer_install_malloc_and_free_hooks(&on_sanitizer_malloc, &on_sanitizer_free);
  if (installed == 0) {
    std::fputs("alloc_counter.cc: __sanitizer_install_malloc_and_free_hooks failed\n", stderr);
    std::abort();
  }
  return installed;
}
[[maybe_unused]] const int sanitizer_hooks = install_sanitizer_hooks();

}  // namespace forcecap::testing::detail

#else

// glibc's allocator under its internal names
extern "C" {
void* __libc_malloc(std::size_t size);
void __libc_free(void* p);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void* __libc_valloc(std::size_t size);
void* __libc_pvalloc(std::size_t size);
}

extern "C" {

void* malloc(std::size_t size) noexcept {
  forcecap::testing::detail::count_heap_allocation();
  return __libc_malloc(size);
}

void free(void* p) noexcept { __libc_free(p); }

void* calloc(std::size_t count, std::size_t size) noexcept {
  forcecap::testing::detail::count_heap_allocation();
  return __libc_calloc(count, size);
}

// realloc(p, 0) with p set only frees
void* realloc(void* p, std::size_t size) noexcept {
  if (p == nullptr || size != 0) forcecap::testing::detail::count_heap_allocation();
  return __libc_realloc(p, size);
}

void* reallocarray(void* p, std::size_t count, std::size_t size) noexcept {
  std::size_t bytes = 0;
  if (__builtin_mul_overflow(count, size, &bytes)) {
    errno = ENOMEM;
    return nullptr;
  }
  return realloc(p, bytes);
}

void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  forcecap::testing::detail::count_heap_allocation();
  return __libc_memalign(alignment, size);
}

void* memalign(std::size_t alignment, std::size_t size) noexcept {
  forcecap::testing::detail::count_heap_allocation();
  return __libc_memalign(alignment, size);
}

int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  // a power of two and a multiple of sizeof(void*)
  if (alignment == 0 || alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) {
    return EINVAL;
  }
  forcecap::testing::detail::count_heap_allocation();
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}

void* valloc(std::size_t size) noexcept {
  forcecap::testing::detail::count_heap_allocation();
  return __libc_valloc(size);
}

void* pvalloc(std::size_t size) noexcept {
  forcecap::testing::detail::count_heap_allocation();
  return __libc_pvalloc(size);
}

}  // extern "C"

#endif

#ifndef FORCECAP_ALLOC_COUNTER_ASAN

namespace forcecap::testing::detail {

// operator new's memory: straight from glibc, counted here
inline void* heap_alloc(std::size_t n) {
  count_heap_allocation();
  return __libc_malloc(n);
}

inline void* heap_aligned_alloc(std::size_t alignment, std::size_t n) {
  count_heap_allocation();
  return __libc_memalign(alignment, n);
}

inline void* counted_alloc(std::size_t n) {
  new_calls.fetch_add(1, std::memory_order_relaxed);
  void* p = heap_alloc(n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}

inline void* counted_aligned_alloc(std::size_t n, std::align_val_t al) {
  new_calls.fetch_add(1, std::memory_order_relaxed);
  const std::size_t a = static_cast<std::size_t>(al);
  // aligned_alloc needs a size that is a multiple of the alignment
  const std::size_t size = ((n == 0 ? 1 : n) + a - 1) / a * a;
  void* p = heap_aligned_alloc(a, size);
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

#endif  // !FORCECAP_ALLOC_COUNTER_ASAN
