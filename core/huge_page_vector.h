// Large output arrays on transparent huge pages.
//
// Page faults on first touch cost as much as the triangulation itself for
// meshes of millions of simplices. glibc serves large allocations with
// fresh mmap'd pages, so advising the reserved range before it is first
// written lets the kernel back it with 2 MiB pages (when THP is in madvise
// or always mode; otherwise this is a no-op).
#ifndef DIAMESH_CORE_HUGE_PAGE_VECTOR_H_
#define DIAMESH_CORE_HUGE_PAGE_VECTOR_H_

#include <sys/mman.h>

#include <cstdint>
#include <vector>

namespace diamesh {

// [in,out] v: empty or not; reserves capacity for n elements and advises
// the kernel to use huge pages for the untouched part of the buffer.
template <typename T>
void ReserveOnHugePages(std::vector<T>& v, size_t n) {
  v.reserve(n);
  constexpr uintptr_t kHuge = uintptr_t{2} << 20;
  const uintptr_t begin = reinterpret_cast<uintptr_t>(v.data() + v.size());
  const uintptr_t end = reinterpret_cast<uintptr_t>(v.data() + v.capacity());
  const uintptr_t lo = (begin + kHuge - 1) & ~(kHuge - 1);
  const uintptr_t hi = end & ~(kHuge - 1);
  if (hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
}

}  // namespace diamesh

#endif  // DIAMESH_CORE_HUGE_PAGE_VECTOR_H_
