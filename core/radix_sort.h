// LSD radix sort of (key, value) pairs by key, for the vertex numbering of
// the triangulation: sequential passes instead of random hash probes.
#ifndef DIAMESH_CORE_RADIX_SORT_H_
#define DIAMESH_CORE_RADIX_SORT_H_

#include <array>
#include <cstdint>
#include <cstddef>
#include <utility>

namespace diamesh {

struct KeyValue {
  uint64_t key;
  uint32_t value;
};

// Sorts n items by key (stable), using only the low key_bits bits of the
// keys (higher bits must be zero). [in,out] items and scratch: n each; the
// result is in items.
inline void RadixSortByKey(KeyValue* items, KeyValue* scratch, size_t n, int key_bits) {
  constexpr int kDigit = 11;
  constexpr size_t kBuckets = size_t{1} << kDigit;
  const int passes = (key_bits + kDigit - 1) / kDigit;
  // 11-bit digits: the 2048 counters stay in L1.
  for (int p = 0; p < passes; ++p) {
    const int shift = p * kDigit;
    std::array<size_t, kBuckets> count{};
    for (size_t i = 0; i < n; ++i) ++count[(items[i].key >> shift) & (kBuckets - 1)];
    size_t sum = 0;
    for (size_t& c : count) {
      const size_t m = c;
      c = sum;
      sum += m;
    }
    for (size_t i = 0; i < n; ++i) {
      scratch[count[(items[i].key >> shift) & (kBuckets - 1)]++] = items[i];
    }
    std::swap(items, scratch);
  }
  if (passes % 2 == 1) {
    // The result is in the caller's scratch: copy it back.
    for (size_t i = 0; i < n; ++i) scratch[i] = items[i];
  }
}

}  // namespace diamesh

#endif  // DIAMESH_CORE_RADIX_SORT_H_
