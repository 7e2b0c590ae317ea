#include "core/util/key_numbering.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

namespace diamesh {
namespace {

// A stream of keys with repeats near each other (what the cache catches)
// and far apart (what only the sort merges).
std::vector<uint64_t> KeysWithRepeats(size_t n, int key_bits, std::mt19937_64& rng) {
  std::vector<uint64_t> keys;
  for (size_t i = 0; i < n; ++i) {
    const uint64_t r = rng() % 4;
    if (r == 0 && !keys.empty()) {
      keys.push_back(keys[keys.size() - 1 - rng() % std::min<size_t>(keys.size(), 8)]);
    } else if (r == 1 && !keys.empty()) {
      keys.push_back(keys[rng() % keys.size()]);
    } else {
      keys.push_back(rng() & ((uint64_t{1} << key_bits) - 1));
    }
  }
  return keys;
}

// Lists the slots of keys as the callers do: repeats the cache catches
// become aliases, the rest items.
std::vector<KeyValue> ListSlots(const std::vector<uint64_t>& keys, std::vector<uint32_t>& ids,
                                size_t& aliases) {
  RecentKeys<KeyValue> recent;
  recent.Reset(keys.size(), KeyValue{~uint64_t{0}, 0});
  std::vector<KeyValue> items;
  ids.assign(keys.size(), 0);
  aliases = 0;
  for (size_t i = 0; i < keys.size(); ++i) {
    const uint32_t slot = static_cast<uint32_t>(i);
    if (AliasRecentRepeat(recent, keys[i], slot, ids[i])) {
      EXPECT_TRUE(ids[i] & kAliasFlag);
      EXPECT_EQ(keys[ids[i] & ~kAliasFlag], keys[i]);
      ++aliases;
    } else {
      items.push_back({keys[i], slot});
    }
  }
  return items;
}

TEST(KeyNumbering, NumbersDistinctKeysInKeyOrder) {
  for (const size_t n : {size_t{0}, size_t{1}, size_t{1000}, size_t{200000}}) {
    for (const int key_bits : {12, 30, 63}) {
      std::mt19937_64 rng(n * 131 + key_bits);
      const std::vector<uint64_t> keys = KeysWithRepeats(n, key_bits, rng);
      std::vector<uint32_t> ids;
      size_t aliases = 0;
      std::vector<KeyValue> items = ListSlots(keys, ids, aliases);
      std::vector<KeyValue> scratch(items.size());
      std::vector<uint64_t> distinct;
      NumberDistinctKeys(items.data(), scratch.data(), items.size(), key_bits, ids.data(),
                         distinct);
      std::vector<uint64_t> want = keys;
      std::sort(want.begin(), want.end());
      want.erase(std::unique(want.begin(), want.end()), want.end());
      ASSERT_EQ(distinct, want) << n << " keys of " << key_bits << " bits";
      for (size_t i = 0; i < n; ++i) {
        const uint32_t id = ResolveAlias(ids.data(), ids[i]);
        ASSERT_LT(id, distinct.size());
        ASSERT_EQ(distinct[id], keys[i]) << "slot " << i;
      }
      if (n >= 1000) {
        EXPECT_GT(aliases, n / 8) << "the cache caught too few near repeats";
      }
    }
  }
}

TEST(KeyNumbering, LooksKeysUpInASortedList) {
  std::mt19937_64 rng(17);
  const int key_bits = 24;
  const std::vector<uint64_t> keys = KeysWithRepeats(50000, key_bits, rng);
  // About half the keys are in the list.
  std::vector<uint64_t> sorted;
  for (uint64_t k : keys) {
    if (k % 2 == 0) sorted.push_back(k);
  }
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  std::vector<uint32_t> ids;
  size_t aliases = 0;
  std::vector<KeyValue> items = ListSlots(keys, ids, aliases);
  std::vector<KeyValue> scratch(items.size());
  constexpr uint32_t kAbsent = kAliasFlag - 1;
  LookUpSortedKeys(items.data(), scratch.data(), items.size(), key_bits, sorted, kAbsent,
                   ids.data());
  for (size_t i = 0; i < keys.size(); ++i) {
    const uint32_t id = ResolveAlias(ids.data(), ids[i]);
    const auto it = std::lower_bound(sorted.begin(), sorted.end(), keys[i]);
    if (it != sorted.end() && *it == keys[i]) {
      ASSERT_EQ(id, static_cast<uint32_t>(it - sorted.begin())) << "slot " << i;
    } else {
      ASSERT_EQ(id, kAbsent) << "slot " << i;
    }
  }
}

}  // namespace
}  // namespace diamesh
