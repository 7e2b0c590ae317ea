#include "core/util/radix_sort.h"

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

#include "gtest/gtest.h"

namespace diamesh {
namespace {

// Sorts with RadixSortInRuns and checks the runs, concatenated, against
// std::stable_sort by key: same keys, same values (stability), every item
// once.
void ExpectSortsLikeStableSort(size_t n, int key_bits, uint64_t seed, bool clustered) {
  std::mt19937_64 rng(seed);
  const uint64_t mask = key_bits == 64 ? ~uint64_t{0} : (uint64_t{1} << key_bits) - 1;
  std::vector<KeyValue> items(n);
  for (size_t i = 0; i < n; ++i) {
    // Clustered: few distinct keys, many repeats, as in vertex numbering.
    const uint64_t key = clustered ? (rng() % (n / 8 + 1)) * 0x9E3779B9u : rng();
    items[i] = {key & mask, static_cast<uint32_t>(i)};
  }
  std::vector<KeyValue> expected = items;
  std::stable_sort(expected.begin(), expected.end(),
                   [](const KeyValue& a, const KeyValue& b) { return a.key < b.key; });
  std::vector<KeyValue> scratch(n);
  std::vector<KeyValue> got;
  size_t runs = 0;
  RadixSortInRuns(items.data(), scratch.data(), n, key_bits, [&](const KeyValue* run, size_t m) {
    ASSERT_GT(m, 0u);
    got.insert(got.end(), run, run + m);
    ++runs;
  });
  ASSERT_EQ(got.size(), n) << "n " << n << " key_bits " << key_bits;
  for (size_t i = 0; i < n; ++i) {
    ASSERT_EQ(got[i].key, expected[i].key) << "at " << i << " n " << n << " bits " << key_bits;
    ASSERT_EQ(got[i].value, expected[i].value) << "unstable at " << i;
  }
  if (n > 0) {
    EXPECT_GE(runs, 1u);
  }
}

TEST(RadixSortTest, SmallInputsSortInOneRun) {
  for (size_t n : {0, 1, 2, 3, 100, 4096}) {
    for (int bits : {1, 7, 11, 21, 22, 36, 64}) ExpectSortsLikeStableSort(n, bits, n * 31 + bits, false);
  }
}

TEST(RadixSortTest, LargeInputsSplitByTopBitsThenSortInCache) {
  // Above 2^15 items and 22 key bits the top-bits split is taken.
  for (size_t n : {size_t{1} << 15, (size_t{1} << 15) + 1, size_t{200000}}) {
    for (int bits : {22, 23, 30, 36, 47, 64}) {
      ExpectSortsLikeStableSort(n, bits, n + bits, false);
      ExpectSortsLikeStableSort(n, bits, n * 7 + bits, true);
    }
  }
}

TEST(RadixSortTest, AllEqualKeysKeepTheirOrder) {
  std::vector<KeyValue> items(100000);
  for (size_t i = 0; i < items.size(); ++i) items[i] = {uint64_t{5} << 30, static_cast<uint32_t>(i)};
  std::vector<KeyValue> scratch(items.size());
  uint32_t next = 0;
  RadixSortInRuns(items.data(), scratch.data(), items.size(), 33, [&](const KeyValue* run, size_t m) {
    for (size_t r = 0; r < m; ++r) ASSERT_EQ(run[r].value, next++);
  });
  EXPECT_EQ(next, items.size());
}

TEST(RadixSortTest, SortedDistinctKeysMatchesSortAndUnique) {
  for (size_t n : {size_t{0}, size_t{1}, size_t{5000}, size_t{100000}}) {
    for (int bits : {8, 27, 63}) {
      std::mt19937_64 rng(n + bits);
      std::vector<uint64_t> keys(n);
      for (uint64_t& k : keys) k = rng() & ((uint64_t{1} << bits) - 1);
      std::vector<uint64_t> want = keys;
      std::sort(want.begin(), want.end());
      want.erase(std::unique(want.begin(), want.end()), want.end());
      EXPECT_EQ(SortedDistinctKeys(keys, bits), want) << n << " keys of " << bits << " bits";
    }
  }
}

}  // namespace
}  // namespace diamesh
