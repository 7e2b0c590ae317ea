// Sorting the first n entries of a small std::array (a simplex's or a
// facet's d + 1 <= 7 vertices).
#ifndef DIAMESH_CORE_UTIL_SORT_PREFIX_H_
#define DIAMESH_CORE_UTIL_SORT_PREFIX_H_

#include <array>
#include <cstddef>
#include <utility>

namespace diamesh {

// Sorts a[0, n) ascending by insertion, [in] 0 <= n <= N. For these few
// entries it is as fast as std::sort, and g++ 12 at -O3 does not see
// std::sort's heap paths index past N here (a false -Warray-bounds).
template <typename T, size_t N>
void SortPrefix(std::array<T, N>& a, int n) {
  for (int i = 1; i < n; ++i) {
    for (int j = i; j > 0 && a[j] < a[j - 1]; --j) std::swap(a[j - 1], a[j]);
  }
}

}  // namespace diamesh

#endif  // DIAMESH_CORE_UTIL_SORT_PREFIX_H_
