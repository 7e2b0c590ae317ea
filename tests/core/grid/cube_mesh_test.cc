// Tests for core/grid/cube_mesh.h: validation (range, tiling, dimension) against
// a brute-force tiling check, RefineWhile and SortMorton.
#include "core/grid/cube_mesh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "core/cubes/cube_mesh_generators.h"

namespace diamesh {
namespace {

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// A random tree's leaves via RefineWhile with a seeded predicate.
CubeMesh RandomMesh(int d, int max_level, uint64_t seed, double p = 0.4) {
  absl::StatusOr<CubeMesh> m = RefineWhile(d, max_level, [&](const Cube& c) {
    if (c.level == 0) return true;
    const uint64_t h = Mix64(seed * 7919 + MortonEncode(d, c.level, c.pos) * 64 + c.level);
    return static_cast<double>(h >> 11) * 0x1p-53 < p;
  });
  EXPECT_TRUE(m.ok()) << m.status();
  return *m;
}

// Brute force: the cubes tile the domain iff their volumes sum to 1 and no
// two have overlapping interiors.
bool RefTiles(const CubeMesh& m) {
  const int d = m.dim;
  if (m.cubes.empty()) return false;
  const int L = MaxLevelOf(m);
  unsigned __int128 volume = 0;
  for (const Cube& c : m.cubes) volume += static_cast<unsigned __int128>(1) << (d * (L - c.level));
  if (volume != static_cast<unsigned __int128>(1) << (d * L)) return false;
  for (size_t a = 0; a < m.cubes.size(); ++a) {
    for (size_t b = a + 1; b < m.cubes.size(); ++b) {
      bool overlap = true;
      for (int k = 0; k < d && overlap; ++k) {
        const int64_t alo = int64_t{m.cubes[a].pos[k]} << (L - m.cubes[a].level);
        const int64_t ahi = alo + (int64_t{1} << (L - m.cubes[a].level));
        const int64_t blo = int64_t{m.cubes[b].pos[k]} << (L - m.cubes[b].level);
        const int64_t bhi = blo + (int64_t{1} << (L - m.cubes[b].level));
        overlap = std::max(alo, blo) < std::min(ahi, bhi);
      }
      if (overlap) return false;
    }
  }
  return true;
}

bool InMortonOrder(const CubeMesh& m) {
  const int L = MaxLevelOf(m);
  unsigned __int128 expect = 0;
  for (const Cube& c : m.cubes) {
    if (static_cast<unsigned __int128>(AnchorKey(m.dim, L, c)) != expect) return false;
    expect += static_cast<unsigned __int128>(1) << (m.dim * (L - c.level));
  }
  return expect == static_cast<unsigned __int128>(1) << (m.dim * L);
}

TEST(ValidateCubeMesh, AcceptsValidMeshes) {
  for (int d = kMinDim; d <= kMaxDim; ++d) {
    EXPECT_TRUE(ValidateCubeMesh(CubeMesh{d, {Cube{}}}).ok());
    const CubeMesh m = RandomMesh(d, d <= 3 ? 5 : 2, 1);
    EXPECT_TRUE(ValidateCubeMesh(m).ok()) << ValidateCubeMesh(m);
    EXPECT_FALSE(FindTilingError(m).has_value());
    EXPECT_FALSE(FindRangeError(m).has_value());
  }
}

TEST(ValidateCubeMesh, BadDim) {
  for (int d : {-1, 0, 1, 7, 64}) {
    const absl::Status st = ValidateCubeMesh(CubeMesh{d, {Cube{}}});
    EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument) << d;
    EXPECT_TRUE(Contains(std::string(st.message()), "dim")) << st;
  }
}

TEST(FindRangeError, Levels) {
  for (int d = kMinDim; d <= kMaxDim; ++d) {
    CubeMesh m{d, {Cube{}}};
    m.cubes[0].level = MaxLevel(d) + 1;
    auto e = FindRangeError(m);
    ASSERT_TRUE(e.has_value()) << d;
    EXPECT_EQ(e->first, 0u);
    EXPECT_TRUE(Contains(e->second, "level")) << e->second;
    EXPECT_FALSE(ValidateCubeMesh(m).ok());
    m.cubes[0].level = -1;
    EXPECT_TRUE(FindRangeError(m).has_value());
    EXPECT_FALSE(ValidateCubeMesh(m).ok());
    // MaxLevel itself is in range.
    m.cubes[0].level = MaxLevel(d);
    EXPECT_FALSE(FindRangeError(m).has_value());
  }
}

TEST(FindRangeError, Indices) {
  // Level 2 in 3D: positions 0..3.
  CubeMesh m = RandomMesh(3, 2, 1, 1.0);  // uniform level 2
  ASSERT_EQ(m.cubes.size(), 64u);
  ASSERT_FALSE(FindRangeError(m).has_value());
  for (int k = 0; k < 3; ++k) {
    CubeMesh bad = m;
    bad.cubes[17].pos[k] = 4;
    auto e = FindRangeError(bad);
    ASSERT_TRUE(e.has_value());
    EXPECT_EQ(e->first, 17u);
    EXPECT_TRUE(Contains(e->second, "axis " + std::to_string(k + 1))) << e->second;
    EXPECT_FALSE(ValidateCubeMesh(bad).ok());
    EXPECT_TRUE(Contains(std::string(ValidateCubeMesh(bad).message()), "cube 17"));
  }
  // A huge index (no overflow in the comparison).
  CubeMesh huge = m;
  huge.cubes[3].pos[0] = 0xffffffffu;
  EXPECT_TRUE(FindRangeError(huge).has_value());
  // A coordinate past dim.
  CubeMesh extra = m;
  extra.cubes[5].pos[3] = 1;
  auto e = FindRangeError(extra);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->first, 5u);
  EXPECT_FALSE(ValidateCubeMesh(extra).ok());
}

TEST(FindTilingError, OverlapsAndGaps) {
  for (int d = kMinDim; d <= 4; ++d) {
    const CubeMesh m = RandomMesh(d, d <= 3 ? 4 : 3, 2, 0.6);
    ASSERT_TRUE(ValidateCubeMesh(m).ok());
    ASSERT_GT(m.cubes.size(), 4u);
    for (size_t i : {size_t{0}, m.cubes.size() / 2, m.cubes.size() - 1}) {
      // Duplicate: an overlap naming the two copies.
      CubeMesh dup = m;
      dup.cubes.push_back(m.cubes[i]);
      auto e = FindTilingError(dup);
      ASSERT_TRUE(e.has_value());
      EXPECT_EQ(e->kind, TilingError::kOverlap);
      EXPECT_EQ(dup.cubes[e->cube], dup.cubes[e->other]);
      EXPECT_TRUE(Contains(e->message, "overlaps")) << e->message;
      EXPECT_FALSE(ValidateCubeMesh(dup).ok());
      // Removed: a gap.
      CubeMesh gap = m;
      gap.cubes.erase(gap.cubes.begin() + i);
      e = FindTilingError(gap);
      ASSERT_TRUE(e.has_value());
      EXPECT_EQ(e->kind, TilingError::kGap);
      EXPECT_TRUE(Contains(e->message, "gap")) << e->message;
      EXPECT_FALSE(ValidateCubeMesh(gap).ok());
      // A child of an existing leaf added: overlap with that leaf.
      if (m.cubes[i].level < MaxLevel(d)) {
        CubeMesh child = m;
        child.cubes.push_back(ChildCube(d, m.cubes[i], (1u << d) - 1));
        e = FindTilingError(child);
        ASSERT_TRUE(e.has_value());
        EXPECT_EQ(e->kind, TilingError::kOverlap);
        // The pair is the leaf and its child.
        EXPECT_EQ(std::minmax(e->cube, e->other),
                  std::minmax(i, child.cubes.size() - 1));
      }
      // Replacing a leaf by its children stays valid.
      if (m.cubes[i].level < MaxLevel(d)) {
        CubeMesh split = m;
        split.cubes.erase(split.cubes.begin() + i);
        for (unsigned j = 0; j < (1u << d); ++j) split.cubes.push_back(ChildCube(d, m.cubes[i], j));
        EXPECT_FALSE(FindTilingError(split).has_value());
      }
    }
  }
  // The empty mesh and a gap at the very end.
  auto e = FindTilingError(CubeMesh{2, {}});
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->kind, TilingError::kGap);
  CubeMesh tail{2, {Cube{1, {0, 0}}, Cube{1, {1, 0}}, Cube{1, {0, 1}}}};
  e = FindTilingError(tail);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->kind, TilingError::kGap);
  // A parent together with all its children: overlap, although the count
  // of "cells" looks plausible.
  CubeMesh both{2, {Cube{}}};
  for (unsigned j = 0; j < 4; ++j) both.cubes.push_back(ChildCube(2, Cube{}, j));
  e = FindTilingError(both);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->kind, TilingError::kOverlap);
}

TEST(FindTilingError, AgreesWithBruteForceOnRandomEdits) {
  std::mt19937_64 rng(4242);
  int valid = 0, invalid = 0;
  for (int d = kMinDim; d <= 4; ++d) {
    for (uint64_t seed = 1; seed <= 4; ++seed) {
      const CubeMesh base = RandomMesh(d, d <= 3 ? 4 : 3, seed);
      for (int rep = 0; rep < 30; ++rep) {
        CubeMesh m = base;
        // A few random edits: split a leaf, merge to a parent (replace a
        // leaf by its parent, keeping or dropping siblings), drop, duplicate.
        const int edits = 1 + static_cast<int>(rng() % 3);
        for (int e = 0; e < edits && !m.cubes.empty(); ++e) {
          const size_t i = rng() % m.cubes.size();
          const Cube c = m.cubes[i];
          switch (rng() % 5) {
            case 0:  // split (valid)
              if (c.level < 5) {
                m.cubes.erase(m.cubes.begin() + i);
                for (unsigned j = 0; j < (1u << d); ++j) m.cubes.push_back(ChildCube(d, c, j));
              }
              break;
            case 1:  // replace by the parent (overlaps the siblings, if any)
              if (c.level > 0) {
                Cube p{c.level - 1, {}};
                for (int k = 0; k < d; ++k) p.pos[k] = c.pos[k] >> 1;
                m.cubes[i] = p;
              }
              break;
            case 2:  // drop
              m.cubes.erase(m.cubes.begin() + i);
              break;
            case 3:  // duplicate
              m.cubes.push_back(c);
              break;
            case 4:  // move to a random position at its level
              for (int k = 0; k < d; ++k) {
                m.cubes[i].pos[k] = c.level ? static_cast<uint32_t>(rng() % (1u << c.level)) : 0;
              }
              break;
          }
        }
        std::shuffle(m.cubes.begin(), m.cubes.end(), rng);
        const bool ref = RefTiles(m);
        ASSERT_EQ(!FindTilingError(m).has_value(), ref) << "d=" << d << " seed=" << seed;
        ASSERT_EQ(ValidateCubeMesh(m).ok(), ref);
        // In Morton order (the order FindTilingError checks without sorting).
        CubeMesh sorted = m;
        SortMorton(sorted);
        ASSERT_EQ(!FindTilingError(sorted).has_value(), ref) << "d=" << d << " seed=" << seed;
        (ref ? valid : invalid)++;
      }
    }
  }
  // Both outcomes are exercised.
  EXPECT_GT(valid, 20);
  EXPECT_GT(invalid, 20);
}

TEST(RefineWhile, MortonOrderValidAndRespectsPredicate) {
  for (int d = kMinDim; d <= kMaxDim; ++d) {
    const int max_level = d <= 3 ? 5 : 2;
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      auto refine = [&](const Cube& c) {
        return c.level == 0 ||
               Mix64(seed ^ (MortonEncode(d, c.level, c.pos) * 131 + c.level)) % 5 < 2;
      };
      absl::StatusOr<CubeMesh> m = RefineWhile(d, max_level, refine);
      ASSERT_TRUE(m.ok());
      EXPECT_EQ(m->dim, d);
      EXPECT_TRUE(ValidateCubeMesh(*m).ok()) << ValidateCubeMesh(*m);
      EXPECT_TRUE(InMortonOrder(*m)) << "d=" << d << " seed=" << seed;
      for (const Cube& c : m->cubes) {
        ASSERT_LE(c.level, max_level);
        // A leaf below max_level was not to be refined; its ancestors were.
        if (c.level < max_level) {
          ASSERT_FALSE(refine(c));
        }
        for (int l = 0; l < c.level; ++l) {
          Cube a{l, {}};
          for (int k = 0; k < d; ++k) a.pos[k] = c.pos[k] >> (c.level - l);
          ASSERT_TRUE(refine(a));
        }
      }
    }
    // Refine nothing: the root; refine everything: 2^(d L) cubes.
    absl::StatusOr<CubeMesh> root = RefineWhile(d, 3, [](const Cube&) { return false; });
    ASSERT_TRUE(root.ok());
    EXPECT_EQ(root->cubes, std::vector<Cube>{Cube{}});
    absl::StatusOr<CubeMesh> all = RefineWhile(d, 2, [](const Cube&) { return true; });
    ASSERT_TRUE(all.ok());
    EXPECT_EQ(all->cubes.size(), size_t{1} << (2 * d));
    EXPECT_TRUE(InMortonOrder(*all));
  }
}

TEST(RefineWhile, RejectsBadArguments) {
  auto any = [](const Cube&) { return true; };
  EXPECT_EQ(RefineWhile(1, 2, any).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(RefineWhile(7, 2, any).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(RefineWhile(2, -1, any).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(RefineWhile(3, MaxLevel(3) + 1, any).status().code(),
            absl::StatusCode::kInvalidArgument);
  // max_level = MaxLevel is accepted (refine one path only).
  absl::StatusOr<CubeMesh> deep = RefineWhile(3, MaxLevel(3), [](const Cube& c) {
    return c.pos[0] == 0 && c.pos[1] == 0 && c.pos[2] == 0;
  });
  ASSERT_TRUE(deep.ok());
  EXPECT_EQ(deep->cubes.size(), 1u + 7u * MaxLevel(3));
  EXPECT_EQ(MaxLevelOf(*deep), MaxLevel(3));
  EXPECT_TRUE(ValidateCubeMesh(*deep).ok()) << ValidateCubeMesh(*deep);
}

TEST(SortMorton, RestoresDepthFirstOrder) {
  std::mt19937_64 rng(7);
  for (int d = kMinDim; d <= kMaxDim; ++d) {
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      const CubeMesh m = RandomMesh(d, d <= 3 ? 5 : 2, seed);
      ASSERT_TRUE(InMortonOrder(m));
      CubeMesh shuffled = m;
      std::shuffle(shuffled.cubes.begin(), shuffled.cubes.end(), rng);
      SortMorton(shuffled);
      EXPECT_EQ(shuffled.cubes, m.cubes) << "d=" << d;
      SortMorton(shuffled);  // idempotent
      EXPECT_EQ(shuffled.cubes, m.cubes);
      // Reversed input.
      CubeMesh rev = m;
      std::reverse(rev.cubes.begin(), rev.cubes.end());
      SortMorton(rev);
      EXPECT_EQ(rev.cubes, m.cubes);
    }
  }
  // Deep 2D mesh at level 30: keys use 60 bits.
  absl::StatusOr<CubeMesh> deep = RefineWhile(2, MaxLevel(2), [](const Cube& c) {
    return c.pos[0] == (1u << c.level) - 1 && c.pos[1] == 0;
  });
  ASSERT_TRUE(deep.ok());
  CubeMesh rev = *deep;
  std::reverse(rev.cubes.begin(), rev.cubes.end());
  SortMorton(rev);
  EXPECT_EQ(rev.cubes, deep->cubes);
  EXPECT_TRUE(InMortonOrder(rev));
  EXPECT_TRUE(ValidateCubeMesh(rev).ok());
}

TEST(CubeMesh, Helpers) {
  EXPECT_EQ(MaxLevelOf(CubeMesh{2, {}}), 0);
  EXPECT_EQ(MaxLevelOf(CubeMesh{2, {Cube{3, {}}, Cube{1, {}}}}), 3);
  const Cube c{1, {1, 0, 1}};
  for (unsigned j = 0; j < 8; ++j) {
    const Cube ch = ChildCube(3, c, j);
    EXPECT_EQ(ch.level, 2);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(ch.pos[k], 2 * c.pos[k] + ((j >> k) & 1u));
  }
  EXPECT_EQ(CubeToString(3, Cube{2, {1, 2, 3}}), "level 2 position 1 2 3");
}

}  // namespace
}  // namespace diamesh
