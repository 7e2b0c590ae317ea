// Radix sort by integer key, for the vertex numbering of the triangulation
// and the split-node sets of balancing: sequential passes instead of
// random hash probes or comparison sorts.
#ifndef DIAMESH_CORE_UTIL_RADIX_SORT_H_
#define DIAMESH_CORE_UTIL_RADIX_SORT_H_

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace diamesh {

struct KeyValue {
  uint64_t key;
  uint32_t value;
};

namespace radix_sort_internal {

constexpr int kMaxDigit = 11;  // 2048 counters per digit stay in L1
constexpr int kMaxPasses = 6;  // 64-bit keys

// Stable LSD passes over n items on key bits [0, bits), ping-ponging
// between from and to; returns the array that holds the result. All digit
// histograms are counted in one read.
template <typename Item, typename KeyOf>
Item* LsdPasses(Item* from, Item* to, size_t n, int bits, KeyOf key) {
  if (bits <= 0 || n <= 1) return from;
  const int passes = (bits + kMaxDigit - 1) / kMaxDigit;
  const int digit = (bits + passes - 1) / passes;
  const uint64_t mask = (uint64_t{1} << digit) - 1;
  const size_t buckets = size_t{1} << digit;
  std::array<std::array<uint32_t, size_t{1} << kMaxDigit>, kMaxPasses> count;
  for (int p = 0; p < passes; ++p) std::fill_n(count[p].begin(), buckets, 0);
  for (size_t i = 0; i < n; ++i) {
    const uint64_t k = key(from[i]);
    for (int p = 0; p < passes; ++p) ++count[p][(k >> (p * digit)) & mask];
  }
  for (int p = 0; p < passes; ++p) {
    uint32_t sum = 0;
    for (size_t b = 0; b < buckets; ++b) sum += std::exchange(count[p][b], sum);
  }
  for (int p = 0; p < passes; ++p) {
    const int shift = p * digit;
    uint32_t* c = count[p].data();
    for (size_t i = 0; i < n; ++i) to[c[(key(from[i]) >> shift) & mask]++] = from[i];
    std::swap(from, to);
  }
  return from;
}

}  // namespace radix_sort_internal

// Sorts n items by key(item) (stable), using only the low key_bits bits of
// the keys (higher bits must be zero), and hands the result to
// visit(run, m) as consecutive non-empty runs that together hold the n
// items in key order. [in,out] items and scratch: n each, both
// overwritten. n < 2^32.
//
// Large inputs are split first by their top 11 bits (one pass through
// memory); each bucket is then sorted by LSD passes and visited while it
// is in cache. The passes that miss the cache stay two at any size and key
// width, where a plain LSD sort needs one per 11 bits.
template <typename Item, typename KeyOf, typename Visit>
void RadixSortInRuns(Item* items, Item* scratch, size_t n, int key_bits, KeyOf key,
                     Visit&& visit) {
  using radix_sort_internal::LsdPasses;
  constexpr size_t kInCache = size_t{1} << 15;  // 512 KiB of 16-byte items
  constexpr int kTop = radix_sort_internal::kMaxDigit;
  if (n <= kInCache || key_bits <= 2 * kTop) {
    if (n > 0) visit(static_cast<const Item*>(LsdPasses(items, scratch, n, key_bits, key)), n);
    return;
  }
  const int shift = key_bits - kTop;
  std::vector<size_t> start(size_t{1} << kTop, 0);
  for (size_t i = 0; i < n; ++i) ++start[key(items[i]) >> shift];
  size_t sum = 0;
  for (size_t& c : start) sum += std::exchange(c, sum);
  std::vector<size_t> next = start;
  for (size_t i = 0; i < n; ++i) scratch[next[key(items[i]) >> shift]++] = items[i];
  for (size_t b = 0; b < start.size(); ++b) {
    const size_t lo = start[b], m = next[b] - lo;
    if (m > 0) {
      visit(static_cast<const Item*>(LsdPasses(scratch + lo, items + lo, m, shift, key)), m);
    }
  }
}

// (key, value) pairs by key.
template <typename Visit>
void RadixSortInRuns(KeyValue* items, KeyValue* scratch, size_t n, int key_bits,
                     Visit&& visit) {
  RadixSortInRuns(items, scratch, n, key_bits, [](const KeyValue& x) { return x.key; },
                  std::forward<Visit>(visit));
}

// The keys in increasing order, repeats dropped. [in] keys: consumed
// (the sort's input buffer), fewer than 2^32, each < 2^key_bits.
inline std::vector<uint64_t> SortedDistinctKeys(std::vector<uint64_t> keys, int key_bits) {
  std::vector<uint64_t> scratch(keys.size()), out;
  out.reserve(keys.size());
  RadixSortInRuns(
      keys.data(), scratch.data(), keys.size(), key_bits, [](uint64_t k) { return k; },
      [&](const uint64_t* run, size_t m) {
        for (size_t r = 0; r < m; ++r) {
          if (out.empty() || out.back() != run[r]) out.push_back(run[r]);
        }
      });
  return out;
}

// The number of distinct keys. [in] keys: consumed (the sort's input
// buffer), fewer than 2^32, each < 2^key_bits.
inline size_t CountDistinctKeys(std::vector<uint64_t> keys, int key_bits) {
  std::vector<uint64_t> scratch(keys.size());
  size_t count = 0;
  uint64_t last = 0;
  RadixSortInRuns(
      keys.data(), scratch.data(), keys.size(), key_bits, [](uint64_t k) { return k; },
      [&](const uint64_t* run, size_t m) {
        for (size_t r = 0; r < m; ++r) {
          count += count == 0 || run[r] != last;
          last = run[r];
        }
      });
  return count;
}

}  // namespace diamesh

#endif  // DIAMESH_CORE_UTIL_RADIX_SORT_H_
