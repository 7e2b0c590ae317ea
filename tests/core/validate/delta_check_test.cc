// CheckSimplexDelta: real changes of a conforming mesh (splits and merges
// of a CubeTree, triangulated before and after) pass; changes that lose a
// simplex, move a region, or share a facet three times fail with INTERNAL
// naming what failed.
#include "core/validate/delta_check.h"

#include <gtest/gtest.h>

#include <set>
#include <vector>

#include "core/bisection/triangulate.h"
#include "core/cubes/cube_mesh_generators.h"
#include "core/cubes/cube_tree.h"
#include "core/validate/validate.h"

namespace diamesh {
namespace {

using Simplex = std::vector<uint64_t>;  // d+1 packed points

std::set<Simplex> SimplicesOf(const CubeMesh& cubes, int grid) {
  TriangulateOptions opt;
  opt.grid = grid;
  const SimplexMesh m = *Triangulate(cubes, opt);
  std::set<Simplex> out;
  for (size_t t = 0; t < m.num_simplices(); ++t) {
    Simplex s;
    for (int v = 0; v <= m.dim; ++v) s.push_back(PackPoint(m.dim, m.vertex(m.simplex(t)[v])));
    out.insert(s);
  }
  return out;
}

std::vector<uint64_t> Flat(const std::vector<Simplex>& s) {
  std::vector<uint64_t> out;
  for (const Simplex& x : s) out.insert(out.end(), x.begin(), x.end());
  return out;
}

// The simplices of a but not of b.
std::vector<Simplex> Minus(const std::set<Simplex>& a, const std::set<Simplex>& b) {
  std::vector<Simplex> out;
  for (const Simplex& s : a) {
    if (!b.contains(s)) out.push_back(s);
  }
  return out;
}

// CheckSimplexDelta, after checking that both facet methods agree with it
// whenever the volumes balance (so neither hides behind the other).
absl::Status Check(int d, int grid, const std::vector<Simplex>& removed,
                   const std::vector<Simplex>& added) {
  const std::vector<uint64_t> r = Flat(removed), a = Flat(added);
  const absl::Status st = CheckSimplexDelta(d, grid, r.data(), removed.size(), a.data(), added.size());
  if (st.message().find("volume") == std::string_view::npos &&
      st.message().find("degenerate") == std::string_view::npos &&
      st.message().find("negatively oriented") == std::string_view::npos) {
    for (bool exact : {true, false}) {
      const absl::Status f = CheckDeltaFacets(d, grid, r.data(), removed.size(), a.data(), added.size(), exact);
      EXPECT_EQ(f.ok(), st.ok()) << (exact ? "exact: " : "fingerprints: ") << f << " vs " << st;
    }
  }
  return st;
}

Simplex Packed(int d, std::initializer_list<Point> pts) {
  Simplex s;
  for (const Point& p : pts) s.push_back(PackPoint(d, p));
  return s;
}

TEST(PackedSimplexDet, KnownValues) {
  // The unit right triangle and its mirror image: d! volume 1, opposite signs.
  EXPECT_EQ(PackedSimplexDet(2, Packed(2, {{0, 0}, {1, 0}, {0, 1}}).data()), 1);
  EXPECT_EQ(PackedSimplexDet(2, Packed(2, {{0, 0}, {0, 1}, {1, 0}}).data()), -1);
  // The finest 2D grid: coordinates up to 2^31, det 2^62 exactly.
  const uint32_t top = uint32_t{1} << 31;
  EXPECT_EQ(PackedSimplexDet(2, Packed(2, {{0, 0}, {top, 0}, {0, top}}).data()),
            static_cast<__int128>(1) << 62);
  // A 6D Kuhn simplex scaled by 2^9 (MaxGridLevel(6)): 2^54.
  const uint32_t h = 1u << 9;
  EXPECT_EQ(PackedSimplexDet(6, Packed(6, {{0, 0, 0, 0, 0, 0},
                                           {h, 0, 0, 0, 0, 0},
                                           {h, h, 0, 0, 0, 0},
                                           {h, h, h, 0, 0, 0},
                                           {h, h, h, h, 0, 0},
                                           {h, h, h, h, h, 0},
                                           {h, h, h, h, h, h}}).data()),
            static_cast<__int128>(1) << 54);
  EXPECT_EQ(PackedSimplexDet(3, Packed(3, {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 1}}).data()), 0);
}

// Random simplices with coordinates anywhere on the finest grid of each
// dimension: |det| is validate.h's ScaledVolume, computed another way.
TEST(PackedSimplexDet, MatchesScaledVolumeOnTheFinestGrids) {
  uint64_t rng = 7;
  for (int d = 2; d <= 6; ++d) {
    const uint64_t top = uint64_t{1} << MaxGridLevel(d);
    for (int trial = 0; trial < 200; ++trial) {
      SimplexMesh m;
      m.dim = d;
      m.grid = MaxGridLevel(d);
      std::vector<uint64_t> packed;
      for (int v = 0; v <= d; ++v) {
        Point p{};
        for (int k = 0; k < d; ++k) {
          rng = rng * 6364136223846793005ull + 1442695040888963407ull;
          // Half the coordinates at the ends of the range, the worst case.
          const uint64_t r = rng >> 11;
          p[k] = static_cast<uint32_t>(r % 4 == 0 ? 0 : r % 4 == 1 ? top : (r >> 2) % (top + 1));
          m.coords.push_back(p[k]);
        }
        packed.push_back(PackPoint(d, p));
        m.simplices.push_back(static_cast<uint32_t>(v));
      }
      const __int128 det = PackedSimplexDet(d, packed.data());
      const unsigned __int128 want = ScaledVolume(m, 0);
      EXPECT_TRUE((det < 0 ? static_cast<unsigned __int128>(-det) : static_cast<unsigned __int128>(det)) == want)
          << "d=" << d << " trial " << trial;
    }
  }
}

// Every split and merge of a random walk over a CubeTree, as the difference
// of the whole triangulations before and after, passes.
TEST(CheckSimplexDelta, RealChangesPass) {
  for (int d = 2; d <= 4; ++d) {
    const int L = d == 4 ? 3 : 5;
    CubeTree tree = *CubeTree::Create(*GenerateCubeMesh(d, GeneratorKind::kUniform, 1), L);
    std::set<Simplex> before = SimplicesOf(tree.ToMesh(), tree.grid());
    uint64_t rng = 99 + d;
    int checked = 0;
    for (int step = 0; step < 20; ++step) {
      rng = rng * 6364136223846793005ull + 1442695040888963407ull;
      const CubeMesh now = tree.ToMesh();
      const Cube pick = now.cubes[(rng >> 33) % now.cubes.size()];
      absl::StatusOr<CubeTree::Change> ch;
      if ((rng >> 20) % 4 == 0 && pick.level > 0) {
        Cube parent{pick.level - 1, {}};
        for (int k = 0; k < d; ++k) parent.pos[k] = pick.pos[k] / 2;
        ch = tree.Merge(parent);
      } else if (pick.level < L) {
        ch = tree.Split(pick);
      } else {
        continue;
      }
      if (!ch.ok()) continue;
      const std::set<Simplex> after = SimplicesOf(tree.ToMesh(), tree.grid());
      const absl::Status st = Check(d, tree.grid(), Minus(before, after), Minus(after, before));
      EXPECT_TRUE(st.ok()) << "d=" << d << " step " << step << ": " << st;
      before = after;
      ++checked;
    }
    EXPECT_GE(checked, 10) << "d=" << d;
  }
}

// The first split of the root, as the overflow at MaxLevel(2) made it: the
// 2 triangles of the root replaced by those of one quarter only.
TEST(CheckSimplexDelta, LostSimplicesFailTheVolumeBalance) {
  const int d = 2, grid = 2;
  const std::set<Simplex> root = SimplicesOf(CubeMesh{d, {Cube{}}}, grid);
  const std::vector<Simplex> quarter = {Packed(d, {{0, 0}, {2, 0}, {2, 2}}),
                                        Packed(d, {{0, 0}, {2, 2}, {0, 2}})};
  const absl::Status st = Check(d, grid, {root.begin(), root.end()}, quarter);
  EXPECT_EQ(st.code(), absl::StatusCode::kInternal);
  EXPECT_NE(st.message().find("volume"), std::string_view::npos) << st;
}

// An interior square's two triangles replaced by those of the square next
// to it: the volume balances, the bounding facets do not.
TEST(CheckSimplexDelta, MovedRegionFailsFacePairing) {
  const int d = 2, grid = 3;
  const std::vector<Simplex> removed = {Packed(d, {{2, 2}, {4, 2}, {4, 4}}),
                                        Packed(d, {{2, 2}, {4, 4}, {2, 4}})};
  const std::vector<Simplex> added = {Packed(d, {{4, 2}, {6, 2}, {6, 4}}),
                                      Packed(d, {{4, 2}, {6, 4}, {4, 4}})};
  const absl::Status st = Check(d, grid, removed, added);
  EXPECT_EQ(st.code(), absl::StatusCode::kInternal);
  EXPECT_NE(st.message().find("simplices but not the"), std::string_view::npos) << st;
  // The other diagonal of the same square is a valid change.
  const std::vector<Simplex> flipped = {Packed(d, {{2, 2}, {4, 2}, {2, 4}}),
                                        Packed(d, {{4, 2}, {4, 4}, {2, 4}})};
  EXPECT_TRUE(Check(d, grid, removed, flipped).ok()) << Check(d, grid, removed, flipped);
}

// The lower-left half of the domain replaced by the upper-right half: the
// same volume and the same bounding facet inside the domain (the
// diagonal), but other faces of the domain covered.
TEST(CheckSimplexDelta, BoundaryCoverageIsCompared) {
  const int d = 2, grid = 2;
  const std::vector<Simplex> removed = {Packed(d, {{0, 0}, {4, 0}, {0, 4}})};
  const std::vector<Simplex> added = {Packed(d, {{4, 0}, {4, 4}, {0, 4}})};
  const absl::Status st = Check(d, grid, removed, added);
  EXPECT_EQ(st.code(), absl::StatusCode::kInternal);
  EXPECT_NE(st.message().find("on the domain's face x"), std::string_view::npos) << st;
}

TEST(CheckSimplexDelta, DegenerateAndOverSharedFacetsFail) {
  const int d = 2, grid = 3;
  const Simplex flat = Packed(d, {{0, 0}, {1, 1}, {2, 2}});
  absl::Status st = Check(d, grid, {flat}, {flat});
  EXPECT_EQ(st.code(), absl::StatusCode::kInternal);
  EXPECT_NE(st.message().find("degenerate"), std::string_view::npos) << st;
  // Three triangles on one edge (two overlap), the same on both sides.
  const std::vector<Simplex> three = {Packed(d, {{2, 2}, {4, 2}, {3, 4}}),
                                      Packed(d, {{2, 2}, {4, 2}, {3, 5}}),
                                      Packed(d, {{4, 2}, {2, 2}, {3, 0}})};
  st = Check(d, grid, three, three);
  EXPECT_EQ(st.code(), absl::StatusCode::kInternal);
  EXPECT_NE(st.message().find("shared by more than 2"), std::string_view::npos) << st;
}

TEST(CheckSimplexDelta, AnInvertedAddedSimplexFails) {
  // The same triangle with two vertices swapped: same facets, same |det|.
  const int d = 2, grid = 3;
  const Simplex good = Packed(d, {{0, 0}, {2, 0}, {0, 2}});
  const Simplex inverted = Packed(d, {{2, 0}, {0, 0}, {0, 2}});
  EXPECT_TRUE(Check(d, grid, {good}, {good}).ok()) << Check(d, grid, {good}, {good});
  const absl::Status st = Check(d, grid, {good}, {inverted});
  EXPECT_EQ(st.code(), absl::StatusCode::kInternal);
  EXPECT_NE(st.message().find("added simplex 0 is negatively oriented"), std::string_view::npos)
      << st;
}

}  // namespace
}  // namespace diamesh
