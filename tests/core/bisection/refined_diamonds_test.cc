#include "core/bisection/refined_diamonds.h"

#include <gtest/gtest.h>

#include <cstdint>

#include "core/bisection/triangulate.h"
#include "core/cubes/balance.h"
#include "core/cubes/cube_mesh_generators.h"
#include "core/grid/cube_mesh.h"

namespace diamesh {
namespace {

CubeMesh Balanced(int d, GeneratorKind kind, int level, uint64_t seed) {
  absl::StatusOr<CubeMesh> m = GenerateCubeMesh(d, kind, level, seed);
  EXPECT_TRUE(m.ok()) << m.status();
  return Balance(*m, Connectivity::kEdge);
}

int64_t VerticesOfSigmaH(const CubeMesh& cubes, bool every_cube_centre) {
  TriangulateOptions options;
  options.refine_every_cube_centre = every_cube_centre;
  absl::StatusOr<SimplexMesh> t = Triangulate(cubes, options);
  EXPECT_TRUE(t.ok()) << t.status();
  return t.ok() ? static_cast<int64_t>(t->num_vertices()) : -1;
}

// One level-1 square split into four: its two level-1 neighbours each get
// one refined edge (centred at a corner of C) and refine themselves (a new
// vertex at their centre); nothing else is refined.
TEST(CountRefinedInCubesTest, OneSplitSquare) {
  CubeMesh m;
  m.dim = 2;
  for (unsigned j = 1; j < 4; ++j) m.cubes.push_back(ChildCube(2, Cube{}, j));
  for (unsigned j = 0; j < 4; ++j) m.cubes.push_back(ChildCube(2, ChildCube(2, Cube{}, 0), j));
  ASSERT_TRUE(ValidateCubeMesh(m).ok());
  const RefinedDiamonds r = CountRefinedInCubes(m, false);
  EXPECT_EQ(r.corners, 9 + 5);
  EXPECT_EQ(r.refined, 4);
  EXPECT_EQ(r.new_vertices, 2);
  EXPECT_EQ(VerticesOfSigmaH(m, false), r.corners + r.new_vertices);
  // Every cube's centre as well: the 5 others are new too.
  const RefinedDiamonds v = CountRefinedInCubes(m, true);
  EXPECT_EQ(v.refined, 4 + 5);
  EXPECT_EQ(v.new_vertices, 2 + 5);
  EXPECT_EQ(v.corners, r.corners);
}

// A uniform mesh refines no edge: only the cube centres, and only in the
// variant.
TEST(CountRefinedInCubesTest, UniformRefinesOnlyCentresInTheVariant) {
  for (int d = 2; d <= 4; ++d) {
    SCOPED_TRACE(d);
    const CubeMesh m = Balanced(d, GeneratorKind::kUniform, 2, 1);
    const int64_t cubes = static_cast<int64_t>(m.cubes.size());
    const RefinedDiamonds r = CountRefinedInCubes(m, false);
    EXPECT_EQ(r.refined, 0);
    EXPECT_EQ(r.new_vertices, 0);
    int64_t corners = 1;
    for (int k = 0; k < d; ++k) corners *= 5;
    EXPECT_EQ(r.corners, corners);
    const RefinedDiamonds v = CountRefinedInCubes(m, true);
    EXPECT_EQ(v.refined, cubes);
    EXPECT_EQ(v.new_vertices, cubes);
  }
}

// V(Sigma_h) = V(C) + new refined-diamond centres, for Algorithm 2 and its
// variant, on random balanced meshes.
class RefinedDiamondsDims : public ::testing::TestWithParam<int> {};

TEST_P(RefinedDiamondsDims, VerticesOfSigmaHAreCornersPlusNewCentres) {
  const int d = GetParam();
  const int level = d == 2 ? 6 : d == 3 ? 4 : 3;
  for (uint64_t seed : {1, 2, 3, 7}) {
    for (GeneratorKind kind : {GeneratorKind::kRandom, GeneratorKind::kPoint}) {
      SCOPED_TRACE(testing::Message() << "seed " << seed << " kind " << static_cast<int>(kind));
      const CubeMesh m = Balanced(d, kind, level, seed);
      for (bool every : {false, true}) {
        const RefinedDiamonds r = CountRefinedInCubes(m, every);
        EXPECT_GE(r.refined, r.new_vertices);
        EXPECT_EQ(VerticesOfSigmaH(m, every), r.corners + r.new_vertices) << every;
        if (every) {
          EXPECT_GE(r.refined, static_cast<int64_t>(m.cubes.size()));
        }
      }
      // The variant refines a superset.
      EXPECT_GE(CountRefinedInCubes(m, true).refined, CountRefinedInCubes(m, false).refined);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Dims, RefinedDiamondsDims, ::testing::Values(2, 3, 4));

}  // namespace
}  // namespace diamesh
