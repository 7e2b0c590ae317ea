#include "core/bisection/diamond_levels.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <map>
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

// The decoded Sigma_h (no levels) against the levels Triangulate gave it.
// Triangulate gives the level of the cube of C that holds the simplex; the
// diamond's cube is that cube for every simplex but the class-0 ones that
// refining an edge's diamond inside the cube makes, whose diamond is a
// child cube one level finer. Nothing else tells those apart from the
// Kuhn simplices of a cube of that finer level in C.
class DiamondLevelsDims : public ::testing::TestWithParam<int> {};

TEST_P(DiamondLevelsDims, MatchTriangulateOnDecodedSigmaHButForRefinedEdges) {
  const int d = GetParam();
  const int level = d == 2 ? 6 : d == 3 ? 4 : 3;
  for (uint64_t seed : {1, 5}) {
    for (bool every : {false, true}) {
      SCOPED_TRACE(testing::Message() << "seed " << seed << " every centre " << every);
      absl::StatusOr<CubeMesh> m = GenerateCubeMesh(d, GeneratorKind::kRandom, level, seed);
      ASSERT_TRUE(m.ok()) << m.status();
      TriangulateOptions options;
      options.refine_every_cube_centre = every;
      absl::StatusOr<SimplexMesh> sigma_h =
          Triangulate(Balance(*m, Connectivity::kEdge), options);
      ASSERT_TRUE(sigma_h.ok()) << sigma_h.status();
      ASSERT_EQ(sigma_h->level.size(), sigma_h->num_simplices());
      absl::StatusOr<DiamondRecords> records = EncodeSimplices(*sigma_h);
      ASSERT_TRUE(records.ok()) << records.status();
      SimplexMesh decoded = DecodeToMesh(*records);
      ASSERT_EQ(decoded.num_simplices(), sigma_h->num_simplices());
      decoded.level.clear();
      FillDiamondLevels(decoded);
      ASSERT_EQ(decoded.level.size(), decoded.num_simplices());
      ExpectLevelsFitVolumes(decoded);
      std::map<std::vector<uint64_t>, int> cube_level;
      for (size_t t = 0; t < sigma_h->num_simplices(); ++t) {
        cube_level[SimplexKey(*sigma_h, t)] = sigma_h->level[t];
      }
      int64_t same = 0, finer = 0;
      for (size_t t = 0; t < decoded.num_simplices(); ++t) {
        auto it = cube_level.find(SimplexKey(decoded, t));
        ASSERT_NE(it, cube_level.end()) << "simplex " << t << " is not in Sigma_h";
        if (decoded.level[t] == it->second) {
          ++same;
        } else {
          ASSERT_EQ(decoded.level[t], it->second + 1) << "simplex " << t;
          ASSERT_EQ(decoded.diamond_class[t], 0) << "simplex " << t;
          ++finer;
        }
      }
      EXPECT_GT(same, 0);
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
