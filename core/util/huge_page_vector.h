// Large output arrays on transparent huge pages.
//
// Page faults on first touch cost as much as the triangulation itself for
// meshes of millions of simplices. glibc serves large allocations with
// fresh mmap'd pages, so advising the reserved range before it is first
// written lets the kernel back it with 2 MiB pages (when THP is in madvise
// or always mode; otherwise this is a no-op).
#ifndef DIAMESH_CORE_UTIL_HUGE_PAGE_VECTOR_H_
#define DIAMESH_CORE_UTIL_HUGE_PAGE_VECTOR_H_

#include <sys/mman.h>

#include <cstdint>
#include <cstdlib>
#include <new>
#include <type_traits>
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

// A scratch array of trivially copyable T that is neither zero-filled nor
// copied: memory is touched first by the code that writes it, on huge
// pages where the kernel allows (when it is at least kSmall bytes).
template <typename T>
class HugeBuffer {
  static_assert(std::is_trivially_copyable_v<T>);

 public:
  // Below this many bytes a buffer is plain heap memory. Measured on this
  // project's VM: a first-touch 4 KiB fault costs 2.7-4 us, a 2 MiB
  // huge-page fault 0.26 ms (memory the host has backed before) to 2 ms
  // (memory it took back), so a huge page pays from about 1 MiB, less
  // for buffers that are only partly written (Triangulate's items).
  static constexpr size_t kSmall = size_t{1} << 20;

  HugeBuffer() = default;
  explicit HugeBuffer(size_t n) : size_(n) {
    if (n == 0) return;
    constexpr size_t kHuge = size_t{2} << 20;
    if (n * sizeof(T) < kSmall) {
      // Rounding up to a whole huge page would fault in (and clear) 2 MiB
      // for a few KiB; the heap reuses small blocks between calls instead.
      data_ = static_cast<T*>(std::malloc(n * sizeof(T)));
      if (data_ == nullptr) throw std::bad_alloc();
      return;
    }
    const size_t bytes = (n * sizeof(T) + kHuge - 1) / kHuge * kHuge;
    data_ = static_cast<T*>(std::aligned_alloc(kHuge, bytes));
    if (data_ == nullptr) throw std::bad_alloc();
    madvise(data_, bytes, MADV_HUGEPAGE);
  }
  HugeBuffer(HugeBuffer&& o) noexcept : data_(o.data_), size_(o.size_) {
    o.data_ = nullptr;
    o.size_ = 0;
  }
  HugeBuffer& operator=(HugeBuffer&& o) noexcept {
    std::swap(data_, o.data_);
    std::swap(size_, o.size_);
    return *this;
  }
  HugeBuffer(const HugeBuffer&) = delete;
  HugeBuffer& operator=(const HugeBuffer&) = delete;
  ~HugeBuffer() { std::free(data_); }

  // Makes room for n elements, discarding the contents if it must grow.
  void Grow(size_t n) {
    if (n > size_) *this = HugeBuffer(n);
  }

  T* data() { return data_; }
  const T* data() const { return data_; }
  size_t size() const { return size_; }
  T& operator[](size_t i) { return data_[i]; }
  const T& operator[](size_t i) const { return data_[i]; }

 private:
  T* data_ = nullptr;
  size_t size_ = 0;
};

}  // namespace diamesh

#endif  // DIAMESH_CORE_UTIL_HUGE_PAGE_VECTOR_H_
