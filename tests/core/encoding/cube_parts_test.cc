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
