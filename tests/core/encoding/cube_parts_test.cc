#include "core/encoding/cube_parts.h"

#include <gtest/gtest.h>

#include <map>

#include "core/bisection/triangulate.h"
#include "core/cubes/balance.h"
#include "core/cubes/cube_mesh_generators.h"
#include "core/cubes/vertex_cache.h"
#include "core/encoding/diamond_encoding.h"
#include "core/validate/validate.h"

namespace diamesh {
namespace {

// The union of every cube's parts is exactly the encoding of the whole
// triangulation, and no part is claimed by two cubes.
void ExpectPartsMatchEncoding(const CubeMesh& cubes, bool variant) {
  const int d = cubes.dim;
  const int grid = MaxLevelOf(cubes) + 1;
  const VertexCache cache = VertexCache::Build(cubes, grid);
  std::map<uint64_t, std::vector<uint8_t>> masks;
  for (const Cube& c : cubes.cubes) {
    std::vector<DiamondPart> parts;
    AppendCubeParts(d, grid, c, [&](uint64_t k) { return cache.Contains(k); }, variant, parts);
    ASSERT_FALSE(parts.empty());
    for (const DiamondPart& p : parts) {
      auto& m = masks[p.key];
      m.resize(MaskBytes(d));
      const uint8_t bit = static_cast<uint8_t>(1u << (p.bit & 7));
      EXPECT_FALSE(m[p.bit >> 3] & bit) << "part claimed twice";
      m[p.bit >> 3] |= bit;
    }
  }
  TriangulateOptions opt;
  opt.refine_every_cube_centre = variant;
  const DiamondRecords rec = *EncodeSimplices(*Triangulate(cubes, opt));
  ASSERT_EQ(rec.size(), masks.size());
  size_t r = 0;
  for (const auto& [key, m] : masks) {
    EXPECT_EQ(rec.keys[r], key);
    EXPECT_EQ(std::vector<uint8_t>(rec.mask(r), rec.mask(r) + MaskBytes(d)), m);
    ++r;
  }
}

TEST(CubeParts, UnionIsTheEncoding) {
  for (int d = 2; d <= 4; ++d) {
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      const CubeMesh cubes = Balance(
          *GenerateCubeMesh(d, GeneratorKind::kRandom, d == 4 ? 3 : 4, seed), Connectivity::kEdge);
      ExpectPartsMatchEncoding(cubes, false);
      ExpectPartsMatchEncoding(cubes, true);
    }
  }
}

// EncodeCubes gives EncodeSimplices' records of the triangulation, byte for
// byte: in 2D to 6D, on random, sphere and point meshes (every position
// parity, refined edges, the finest levels of point meshes), in both
// variants, on the smallest grid and on a larger one; and it refuses what
// Triangulate refuses.
TEST(EncodeCubes, EqualsTheEncodingOfTheTriangulation) {
  int cases = 0;
  for (int d = 2; d <= 6; ++d) {
    const int level = d == 2 ? 7 : d == 3 ? 5 : d == 4 ? 3 : 2;
    for (GeneratorKind kind : {GeneratorKind::kRandom, GeneratorKind::kSphere, GeneratorKind::kPoint}) {
      for (bool variant : {false, true}) {
        for (int extra_grid : {0, 2}) {
          SCOPED_TRACE(testing::Message() << "d=" << d << " kind=" << static_cast<int>(kind)
                                          << " every centre=" << variant << " grid+" << extra_grid);
          const CubeMesh cubes = Balance(*GenerateCubeMesh(d, kind, level, 5), Connectivity::kEdge);
          TriangulateOptions opt;
          opt.refine_every_cube_centre = variant;
          if (extra_grid) opt.grid = MaxLevelOf(cubes) + 1 + extra_grid;
          if (opt.grid > MaxGridLevel(d)) continue;
          absl::StatusOr<DiamondRecords> want = EncodeSimplices(*Triangulate(cubes, opt));
          ASSERT_TRUE(want.ok()) << want.status();
          absl::StatusOr<DiamondRecords> got = EncodeCubes(cubes, opt);
          ASSERT_TRUE(got.ok()) << got.status();
          EXPECT_EQ(got->dim, want->dim);
          EXPECT_EQ(got->grid, want->grid);
          ASSERT_EQ(got->keys, want->keys);
          ASSERT_EQ(got->masks, want->masks);
          ++cases;
        }
      }
    }
  }
  EXPECT_GT(cases, 50);
  // The point mesh down to the finest level of 3D.
  const CubeMesh fine = Balance(*GenerateCubeMesh(3, GeneratorKind::kPoint, MaxLevel(3), 2),
                                Connectivity::kEdge);
  EXPECT_EQ(EncodeCubes(fine)->keys, EncodeSimplices(*Triangulate(fine))->keys);
  // Triangulate's refusals: an unbalanced mesh, a gap.
  const CubeMesh unbalanced = *GenerateCubeMesh(2, GeneratorKind::kPoint, 6, 1);
  EXPECT_EQ(EncodeCubes(unbalanced).status().code(), absl::StatusCode::kInvalidArgument);
  CubeMesh gap = *GenerateCubeMesh(2, GeneratorKind::kUniform, 2, 1);
  gap.cubes.pop_back();
  EXPECT_EQ(EncodeCubes(gap).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace diamesh

namespace diamesh {
namespace {

// Applying the deltas of random splits and merges keeps a set of records
// equal to the encoding of the whole triangulation, after every step.
TEST(CubeParts, DeltasTrackTheWholeEncoding) {
  for (int d = 2; d <= 4; ++d) {
    const int max_level = d == 4 ? 3 : 5;
    CubeTree tree = *CubeTree::Create(*GenerateCubeMesh(d, GeneratorKind::kUniform, 1), max_level);
    TriangulateOptions opt;
    opt.grid = tree.grid();
    std::map<uint64_t, std::vector<uint8_t>> masks;
    const DiamondRecords start = *EncodeSimplices(*Triangulate(tree.ToMesh(), opt));
    for (size_t r = 0; r < start.size(); ++r) {
      masks[start.keys[r]] = std::vector<uint8_t>(start.mask(r), start.mask(r) + MaskBytes(d));
    }
    uint64_t rng = 12345 + d;
    for (int step = 0; step < 25; ++step) {
      rng = Mix64(rng);
      const CubeMesh now = tree.ToMesh();
      const Cube pick = now.cubes[rng % now.cubes.size()];
      absl::StatusOr<CubeTree::Change> change;
      if (rng % 4 == 0 && pick.level > 0) {
        Cube parent{pick.level - 1, {}};
        for (int k = 0; k < d; ++k) parent.pos[k] = pick.pos[k] / 2;
        change = tree.Merge(parent);
      } else if (pick.level < max_level) {
        change = tree.Split(pick);
      } else {
        continue;
      }
      if (!change.ok()) continue;
      const PartsDelta delta = CubePartsDelta(tree, *change);
      for (const DiamondPart& p : delta.removed) {
        auto& m = masks[p.key];
        ASSERT_TRUE(m[p.bit >> 3] & (1u << (p.bit & 7))) << "removing an absent part";
        m[p.bit >> 3] &= static_cast<uint8_t>(~(1u << (p.bit & 7)));
        if (std::all_of(m.begin(), m.end(), [](uint8_t b) { return b == 0; })) masks.erase(p.key);
      }
      for (const DiamondPart& p : delta.added) {
        auto& m = masks[p.key];
        m.resize(MaskBytes(d));
        ASSERT_FALSE(m[p.bit >> 3] & (1u << (p.bit & 7))) << "adding a present part";
        m[p.bit >> 3] |= static_cast<uint8_t>(1u << (p.bit & 7));
      }
      ASSERT_TRUE(IsBalanced(tree.ToMesh(), Connectivity::kEdge));
      const DiamondRecords full = *EncodeSimplices(*Triangulate(tree.ToMesh(), opt));
      ASSERT_EQ(full.size(), masks.size()) << "d=" << d << " step " << step;
      size_t r = 0;
      for (const auto& [key, m] : masks) {
        ASSERT_EQ(full.keys[r], key);
        ASSERT_EQ(std::vector<uint8_t>(full.mask(r), full.mask(r) + MaskBytes(d)), m);
        ++r;
      }
    }
  }
}

TEST(CubeTree, SplitRippleEqualsBalanceOfTheRequest) {
  // Splitting leaves one by one with the ripple gives the same mesh as
  // balancing the unbalanced mesh of the same requests.
  for (int d = 2; d <= 3; ++d) {
    CubeTree tree = *CubeTree::Create(*GenerateCubeMesh(d, GeneratorKind::kUniform, 0), 6);
    CubeMesh requested{d, {Cube{}}};
    Point cell{};
    for (int k = 0; k < d; ++k) cell[k] = 21 + 3 * k;
    for (int level = 0; level < 6; ++level) {
      ASSERT_TRUE(tree.Split(tree.Locate(cell)).ok());
    }
    requested = *GenerateCubeMesh(d, GeneratorKind::kUniform, 0);
    // The unbalanced refinement towards the same cell.
    absl::StatusOr<CubeMesh> point = RefineWhile(d, 6, [&](const Cube& c) {
      for (int k = 0; k < d; ++k) {
        if ((cell[k] >> (6 - c.level)) != c.pos[k]) return false;
      }
      return true;
    });
    const CubeMesh expect = Balance(*point, Connectivity::kEdge);
    CubeMesh got = tree.ToMesh();
    SortMorton(got);
    ASSERT_EQ(got.cubes.size(), expect.cubes.size());
    for (size_t i = 0; i < got.cubes.size(); ++i) EXPECT_EQ(got.cubes[i], expect.cubes[i]);
  }
}

}  // namespace
}  // namespace diamesh
