#include "core/triangulate.h"

#include <gtest/gtest.h>

#include "core/balance.h"
#include "core/cube_mesh_generators.h"
#include "core/validate.h"

namespace diamesh {
namespace {

CubeMesh Balanced(int d, GeneratorKind kind, int level, uint64_t seed = 1) {
  absl::StatusOr<CubeMesh> m = GenerateCubeMesh(d, kind, level, seed);
  EXPECT_TRUE(m.ok()) << m.status();
  return Balance(*m, Connectivity::kEdge);
}

void ExpectValid(const CubeMesh& cubes) {
  absl::StatusOr<SimplexMesh> t = Triangulate(cubes);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_TRUE(CheckConforming(*t).ok()) << CheckConforming(*t);
  EXPECT_TRUE(CheckVolume(*t).ok()) << CheckVolume(*t);
  EXPECT_TRUE(CheckTheorem51(*t, cubes.cubes.size()).ok());
  EXPECT_LE(CountShapeClasses(*t), cubes.dim);
  EXPECT_LE(MaxValence(*t), Factorial(cubes.dim) << cubes.dim);
  EXPECT_EQ(static_cast<int64_t>(t->num_simplices()), ClosedFormSimplexCount(cubes));
}

class TriangulateDims : public ::testing::TestWithParam<int> {};

TEST_P(TriangulateDims, UniformGivesKuhnCount) {
  const int d = GetParam();
  const CubeMesh cubes = Balanced(d, GeneratorKind::kUniform, d <= 3 ? 3 : 2);
  absl::StatusOr<SimplexMesh> t = Triangulate(cubes);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_EQ(t->num_simplices(), cubes.cubes.size() * Factorial(d));
  ExpectValid(cubes);
}

TEST_P(TriangulateDims, PointCascade) {
  const int d = GetParam();
  ExpectValid(Balanced(d, GeneratorKind::kPoint, d <= 3 ? 6 : (d == 4 ? 4 : 3)));
}

TEST_P(TriangulateDims, RandomSeeds) {
  const int d = GetParam();
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    ExpectValid(Balanced(d, GeneratorKind::kRandom, d <= 3 ? 5 : 3, seed));
  }
}

INSTANTIATE_TEST_SUITE_P(D, TriangulateDims, ::testing::Values(2, 3, 4, 5));

}  // namespace
}  // namespace diamesh
