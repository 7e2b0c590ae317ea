// Point numbering by sorting keys, the mechanism Triangulate,
// IndexExpanded and the Plantinga-Vegter lookups share: a hash index of
// every point misses the cache on most probes once a mesh outgrows it,
// while radix sort passes are sequential.
//
// The caller gives each point occurrence a slot. Occurrences of one point
// mostly come close together (neighbouring cubes in Morton order, the
// simplices of one diamond), so a cache of recent keys catches most
// repeats: a repeat's id is its first slot flagged with kAliasFlag, and
// only first occurrences go to the sort as (key, slot) items. After the
// sort, ResolveAlias gives every slot its point's id.
#ifndef DIAMESH_CORE_UTIL_KEY_NUMBERING_H_
#define DIAMESH_CORE_UTIL_KEY_NUMBERING_H_

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/util/radix_sort.h"
#include "core/util/recent_keys.h"

namespace diamesh {

// Marks an id as an alias of an earlier slot. Slots and ids stay below it.
inline constexpr uint32_t kAliasFlag = uint32_t{1} << 31;

// [in,out] recent: keys seen recently with their first slots. If key is
// one of them, sets [out] id to that slot | kAliasFlag and returns true.
// Otherwise remembers (key, slot) and returns false: the caller lists the
// item for the sort.
inline bool AliasRecentRepeat(RecentKeys<KeyValue>& recent, uint64_t key, uint32_t slot,
                              uint32_t& id) {
  KeyValue& seen = recent.Slot(key);
  if (seen.key == key) {
    id = seen.value | kAliasFlag;
    return true;
  }
  seen = {key, slot};
  return false;
}

// Numbers the distinct keys of n items 0, 1, ... in increasing key order:
// ids[item.value] = its key's number, and [out] keys gets the distinct
// keys in that order (appended). [in,out] items, scratch: n each,
// overwritten. [in] key_bits: every key < 2^key_bits.
inline void NumberDistinctKeys(KeyValue* items, KeyValue* scratch, size_t n, int key_bits,
                               uint32_t* ids, std::vector<uint64_t>& keys) {
  RadixSortInRuns(items, scratch, n, key_bits, [&](const KeyValue* run, size_t m) {
    for (size_t r = 0; r < m; ++r) {
      if (keys.empty() || run[r].key != keys.back()) keys.push_back(run[r].key);
      ids[run[r].value] = static_cast<uint32_t>(keys.size() - 1);
    }
  });
}

// Looks the keys of n items up in [in] sorted (ascending, distinct):
// ids[item.value] = the key's index in sorted, or absent. Other [in,out]
// and [in] as for NumberDistinctKeys.
inline void LookUpSortedKeys(KeyValue* items, KeyValue* scratch, size_t n, int key_bits,
                             const std::vector<uint64_t>& sorted, uint32_t absent,
                             uint32_t* ids) {
  size_t j = 0;
  RadixSortInRuns(items, scratch, n, key_bits, [&](const KeyValue* run, size_t m) {
    for (size_t r = 0; r < m; ++r) {
      while (j < sorted.size() && sorted[j] < run[r].key) ++j;
      ids[run[r].value] =
          j < sorted.size() && sorted[j] == run[r].key ? static_cast<uint32_t>(j) : absent;
    }
  });
}

// The id of a slot whose id is [in] id, through its alias if it has one
// (an alias names a first occurrence, which has no alias itself).
inline uint32_t ResolveAlias(const uint32_t* ids, uint32_t id) {
  return id & kAliasFlag ? ids[id & ~kAliasFlag] : id;
}

}  // namespace diamesh

#endif  // DIAMESH_CORE_UTIL_KEY_NUMBERING_H_
