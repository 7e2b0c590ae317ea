#include "core/bisection/diamond_levels.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <array>
#include <map>
#include <set>
#include <utility>
#include <vector>

#include "core/bisection/triangulate.h"
#include "core/cubes/balance.h"
#include "core/cubes/cube_mesh_generators.h"
#include "core/encoding/diamond_encoding.h"
#include "core/validate/validate.h"

namespace diamesh {
namespace {

// A simplex as its sorted packed vertices: the same key in any mesh that
// has it, whatever the vertex numbering.
std::vector<uint64_t> SimplexKey(const SimplexMesh& m, size_t t) {
  std::vector<uint64_t> key;
  for (int i = 0; i <= m.dim; ++i) key.push_back(PackPoint(m.dim, m.vertex(m.simplex(t)[i])));
  std::sort(key.begin(), key.end());
  return key;
}

// A simplex of a class-i diamond in a cube of side h is the Kuhn simplex
// of that cube bisected i times: d! times its volume is h^d / 2^i. So the
// level is right iff that holds with h = 2^(grid - level).
void ExpectLevelsFitVolumes(const SimplexMesh& m) {
  for (size_t t = 0; t < m.num_simplices(); ++t) {
    const int side_bits = m.grid - m.level[t];
    ASSERT_GT(side_bits, 0) << "simplex " << t;
    EXPECT_EQ(ScaledVolume(m, t) << m.diamond_class[t], static_cast<unsigned __int128>(1)
                                                             << (side_bits * m.dim))
        << "simplex " << t << " class " << int{m.diamond_class[t]} << " level "
        << int{m.level[t]};
  }
}

// The decoded Sigma_h, its levels dropped and found again from the
// simplices alone, against the levels Triangulate gave it: equal for every
// simplex, the half-size Kuhn simplices of refined edges (one level finer
// than their cube of C) included.
class DiamondLevelsDims : public ::testing::TestWithParam<int> {};

TEST_P(DiamondLevelsDims, MatchTriangulateOnDecodedSigmaH) {
  const int d = GetParam();
  const int level = d == 2 ? 6 : d == 3 ? 4 : 3;
  for (uint64_t seed : {1, 5}) {
    for (bool every : {false, true}) {
      SCOPED_TRACE(testing::Message() << "seed " << seed << " every centre " << every);
      absl::StatusOr<CubeMesh> m = GenerateCubeMesh(d, GeneratorKind::kRandom, level, seed);
      ASSERT_TRUE(m.ok()) << m.status();
      const CubeMesh balanced = Balance(*m, Connectivity::kEdge);
      TriangulateOptions options;
      options.refine_every_cube_centre = every;
      absl::StatusOr<SimplexMesh> sigma_h = Triangulate(balanced, options);
      ASSERT_TRUE(sigma_h.ok()) << sigma_h.status();
      ASSERT_EQ(sigma_h->level.size(), sigma_h->num_simplices());
      ExpectLevelsFitVolumes(*sigma_h);
      absl::StatusOr<DiamondRecords> records = EncodeSimplices(*sigma_h);
      ASSERT_TRUE(records.ok()) << records.status();
      SimplexMesh decoded = DecodeToMesh(*records);
      ASSERT_EQ(decoded.num_simplices(), sigma_h->num_simplices());
      const std::vector<uint8_t> decoder_levels = decoded.level;
      decoded.level.clear();
      FillDiamondLevels(decoded);
      EXPECT_EQ(decoded.level, decoder_levels);
      std::map<std::vector<uint64_t>, int> triangulate_level;
      for (size_t t = 0; t < sigma_h->num_simplices(); ++t) {
        triangulate_level[SimplexKey(*sigma_h, t)] = sigma_h->level[t];
      }
      for (size_t t = 0; t < decoded.num_simplices(); ++t) {
        auto it = triangulate_level.find(SimplexKey(decoded, t));
        ASSERT_NE(it, triangulate_level.end()) << "simplex " << t << " is not in Sigma_h";
        ASSERT_EQ(decoded.level[t], it->second) << "simplex " << t;
      }
      // Where a simplex's level is not that of its cube of C (the leaf
      // holding its centroid): some simplices, all of class 0, one finer.
      std::set<std::pair<int, uint64_t>> leaves;
      for (const Cube& c : balanced.cubes) leaves.insert({c.level, MortonEncode(d, c.level, c.pos)});
      int64_t finer = 0;
      for (size_t t = 0; t < sigma_h->num_simplices(); ++t) {
        std::array<uint64_t, kMaxDim> sum{};  // (d+1) times the centroid
        for (int v = 0; v <= d; ++v) {
          const Point p = sigma_h->vertex(sigma_h->simplex(t)[v]);
          for (int k = 0; k < d; ++k) sum[k] += p[k];
        }
        int leaf_level = -1;
        for (int l = 0; l < sigma_h->grid && leaf_level < 0; ++l) {
          Point pos{};
          const uint64_t side = (uint64_t{1} << (sigma_h->grid - l)) * (d + 1);
          for (int k = 0; k < d; ++k) pos[k] = static_cast<uint32_t>(sum[k] / side);
          if (leaves.count({l, MortonEncode(d, l, pos)})) leaf_level = l;
        }
        ASSERT_GE(leaf_level, 0) << "simplex " << t;
        if (sigma_h->level[t] != leaf_level) {
          ASSERT_EQ(sigma_h->level[t], leaf_level + 1) << "simplex " << t;
          ASSERT_EQ(sigma_h->diamond_class[t], 0) << "simplex " << t;
          ++finer;
        }
      }
      EXPECT_GT(finer, 0) << "the random meshes refine some edges";
    }
  }
}

// With no refined edge (a uniform mesh) every simplex's diamond is its
// cube's, so the levels are Triangulate's.
TEST_P(DiamondLevelsDims, EqualTriangulateWithoutRefinedEdges) {
  const int d = GetParam();
  absl::StatusOr<CubeMesh> m = GenerateCubeMesh(d, GeneratorKind::kUniform, 2, 1);
  ASSERT_TRUE(m.ok()) << m.status();
  TriangulateOptions options;
  options.refine_every_cube_centre = true;  // class 1 and more too
  absl::StatusOr<SimplexMesh> sigma_h = Triangulate(*m, options);
  ASSERT_TRUE(sigma_h.ok()) << sigma_h.status();
  SimplexMesh levels = *sigma_h;
  FillDiamondLevels(levels);
  EXPECT_EQ(levels.level, sigma_h->level);
  ExpectLevelsFitVolumes(levels);
}

INSTANTIATE_TEST_SUITE_P(Dims, DiamondLevelsDims, ::testing::Values(2, 3, 4));

}  // namespace
}  // namespace diamesh
