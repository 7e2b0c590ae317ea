#include "core/grid/hypercube.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <tuple>
#include <vector>

#include "core/grid/cube_mesh.h"

namespace diamesh { namespace {
TEST(Morton, RoundTrip) {
  for (int d = kMinDim; d <= kMaxDim; ++d) {
    const int L = MaxLevel(d);
    Point p{};
    for (int k = 0; k < d; ++k) p[k] = ((1u << L) - 1) ^ (k * 0x55u & ((1u << L) - 1));
    EXPECT_EQ(MortonDecode(d, L, MortonEncode(d, L, p)), p);
  }
}

TEST(Morton, MaxLevelValues) {
  EXPECT_EQ(MaxLevel(2), 30);
  EXPECT_EQ(MaxLevel(3), 19);
  EXPECT_EQ(MaxLevel(4), 14);
  EXPECT_EQ(MaxLevel(5), 10);
  EXPECT_EQ(MaxLevel(6), 8);
  for (int d = kMinDim; d <= kMaxDim; ++d) {
    EXPECT_EQ(MaxGridLevel(d), MaxLevel(d) + 1);
    // A location code at MaxLevel fits in 64 bits, and a vertex coordinate
    // on the grid MaxGridLevel (up to 2^K inclusive) fits in its field.
    EXPECT_LE(d * MaxLevel(d), 64);
    EXPECT_LE(MaxGridLevel(d) + 1, PointKeyBits(d));
  }
  EXPECT_FALSE(IsSupportedDim(1));
  EXPECT_TRUE(IsSupportedDim(2));
  EXPECT_TRUE(IsSupportedDim(6));
  EXPECT_FALSE(IsSupportedDim(7));
  EXPECT_EQ(Factorial(0), 1);
  EXPECT_EQ(Factorial(5), 120);
  EXPECT_EQ(Factorial(6), 720);
}

TEST(Morton, RandomRoundTripAllLevels) {
  std::mt19937_64 rng(12345);
  for (int d = kMinDim; d <= kMaxDim; ++d) {
    for (int level = 0; level <= MaxLevel(d); ++level) {
      for (int rep = 0; rep < 200; ++rep) {
        Point p{};
        for (int k = 0; k < d; ++k) {
          p[k] = level == 0 ? 0 : static_cast<uint32_t>(rng() & ((uint64_t{1} << level) - 1));
        }
        const uint64_t code = MortonEncode(d, level, p);
        ASSERT_LT(static_cast<unsigned __int128>(code),
                  static_cast<unsigned __int128>(1) << (d * level));
        ASSERT_EQ(MortonDecode(d, level, code), p) << "d=" << d << " level=" << level;
        // And codes decode and re-encode to themselves.
        const uint64_t c2 = d * level == 64 ? rng()
                                            : rng() & ((uint64_t{1} << (d * level)) - 1);
        ASSERT_EQ(MortonEncode(d, level, MortonDecode(d, level, c2)), c2);
      }
    }
  }
}

TEST(Morton, BitLayout) {
  // Bit b of p_k goes to bit b*d + k.
  for (int d = kMinDim; d <= kMaxDim; ++d) {
    const int L = MaxLevel(d);
    for (int k = 0; k < d; ++k) {
      for (int b = 0; b < L; ++b) {
        Point p{};
        p[k] = 1u << b;
        ASSERT_EQ(MortonEncode(d, L, p), uint64_t{1} << (b * d + k)) << d << " " << k << " " << b;
      }
    }
  }
  // The child index j (bit k = upper side on axis k) is the low d bits.
  const Cube parent{2, {1, 2, 3}};
  for (unsigned j = 0; j < 8; ++j) {
    const Cube child = ChildCube(3, parent, j);
    EXPECT_EQ(MortonEncode(3, 3, child.pos), (MortonEncode(3, 2, parent.pos) << 3) | j);
  }
}

// Random trees, listed depth first (the order RefineWhile visits them).
std::vector<Cube> RandomTreeDepthFirst(int d, int max_level, uint64_t seed,
                                       bool leaves_only) {
  std::mt19937_64 rng(seed);
  std::vector<Cube> out;
  std::vector<Cube> stack{Cube{}};
  while (!stack.empty()) {
    const Cube c = stack.back();
    stack.pop_back();
    const bool split = c.level < max_level && (c.level == 0 || rng() % 3 == 0);
    if (!split || !leaves_only) out.push_back(c);
    if (split) {
      for (unsigned j = 1u << d; j-- > 0;) stack.push_back(ChildCube(d, c, j));
    }
  }
  return out;
}

TEST(Morton, AnchorKeyOrderIsDepthFirstOrder) {
  for (int d = kMinDim; d <= kMaxDim; ++d) {
    const int max_level = d <= 3 ? 6 : d == 4 ? 3 : 2;
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      // All nodes (interior ones too): sorting by (AnchorKey, level) gives
      // preorder.
      const std::vector<Cube> pre = RandomTreeDepthFirst(d, max_level, seed, false);
      std::vector<Cube> sorted = pre;
      std::mt19937_64 rng(seed);
      std::shuffle(sorted.begin(), sorted.end(), rng);
      std::sort(sorted.begin(), sorted.end(), [&](const Cube& a, const Cube& b) {
        return std::make_tuple(AnchorKey(d, max_level, a), a.level) <
               std::make_tuple(AnchorKey(d, max_level, b), b.level);
      });
      ASSERT_EQ(sorted, pre) << "d=" << d << " seed=" << seed;
      // Key intervals: a descendant's interval lies within its ancestor's.
      for (const Cube& a : pre) {
        const unsigned __int128 lo = AnchorKey(d, max_level, a);
        const unsigned __int128 hi =
            lo + (static_cast<unsigned __int128>(1) << (d * (max_level - a.level)));
        for (const Cube& b : pre) {
          if (b.level < a.level) continue;
          bool inside = true;
          for (int k = 0; k < d; ++k) {
            inside = inside && (b.pos[k] >> (b.level - a.level)) == a.pos[k];
          }
          const unsigned __int128 key = AnchorKey(d, max_level, b);
          ASSERT_EQ(inside, key >= lo && key < hi);
        }
      }
    }
  }
}

TEST(Morton, AnchorKeyAtMaxLevelUsesAll64Bits) {
  // d=2 at level 30 uses 60 bits; the largest cube key is 2^60 - 1.
  for (int d = kMinDim; d <= kMaxDim; ++d) {
    const int L = MaxLevel(d);
    Cube last{L, {}};
    for (int k = 0; k < d; ++k) last.pos[k] = (1u << L) - 1;
    const uint64_t want = d * L == 64 ? ~uint64_t{0} : (uint64_t{1} << (d * L)) - 1;
    EXPECT_EQ(AnchorKey(d, L, last), want);
    EXPECT_EQ(AnchorKey(d, L, Cube{}), 0u);
  }
}

TEST(PackPoint, RoundTrip) {
  std::mt19937_64 rng(99);
  for (int d = kMinDim; d <= kMaxDim; ++d) {
    const uint32_t top = 1u << MaxGridLevel(d);
    for (int rep = 0; rep < 2000; ++rep) {
      Point p{};
      for (int k = 0; k < d; ++k) {
        // Include the extremes 0 and 2^K often.
        const uint64_t r = rng();
        p[k] = (r & 7) == 0 ? 0 : (r & 7) == 1 ? top : static_cast<uint32_t>((r >> 3) % (top + 1));
      }
      const uint64_t key = PackPoint(d, p);
      ASSERT_EQ(UnpackPoint(d, key), p) << "d=" << d;
    }
    // Distinct points give distinct keys (fields do not overlap).
    Point a{}, b{};
    a[0] = top;
    b[1] = 1;
    EXPECT_NE(PackPoint(d, a), PackPoint(d, b));
  }
}

TEST(CubeCorner, CornersOnFinerGrid) {
  const Cube c{2, {1, 3}};
  // On the grid of level 3 the cube [1/4, 1/2] x [3/4, 1] has corners
  // (2,6), (4,6), (2,8), (4,8).
  EXPECT_EQ(CubeCorner(2, 3, c, 0), (Point{2, 6}));
  EXPECT_EQ(CubeCorner(2, 3, c, 1), (Point{4, 6}));
  EXPECT_EQ(CubeCorner(2, 3, c, 2), (Point{2, 8}));
  EXPECT_EQ(CubeCorner(2, 3, c, 3), (Point{4, 8}));
}
}}
