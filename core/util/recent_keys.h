// A direct-mapped cache of recently seen 64-bit keys. Streams whose repeats
// mostly come close together (points of neighbouring cubes in Morton
// order) drop most repeats through it before a sort, whose passes miss
// the cache at large sizes, has to merge them. A miss only lets a repeat
// through; the caller's sort still merges it.
#ifndef DIAMESH_CORE_UTIL_RECENT_KEYS_H_
#define DIAMESH_CORE_UTIL_RECENT_KEYS_H_

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace diamesh {

// Entry: what the caller keeps per key (the key itself, and any value).
template <typename Entry>
class RecentKeys {
 public:
  // Empties the cache: 2^k entries for the smallest k with 2^k >= expected
  // keys, within [2^8, 2^16] (at most 1 MiB of 16-byte entries, about L2).
  // [in] empty: an entry no real key matches.
  void Reset(size_t expected_keys, const Entry& empty) {
    const int bits = std::clamp(static_cast<int>(std::bit_width(expected_keys)), 8, 16);
    shift_ = 64 - bits;
    table_.assign(size_t{1} << bits, empty);
  }
  // The one entry key maps to (Fibonacci hashing).
  Entry& Slot(uint64_t key) { return table_[(key * 0x9E3779B97F4A7C15u) >> shift_]; }
  // Calls f on every entry (the empty ones too).
  template <typename F>
  void ForEach(F&& f) const {
    for (const Entry& e : table_) f(e);
  }

 private:
  std::vector<Entry> table_;
  int shift_ = 56;
};

}  // namespace diamesh

#endif  // DIAMESH_CORE_UTIL_RECENT_KEYS_H_
