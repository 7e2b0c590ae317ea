#include "core/error_refinement.h"

#include <gtest/gtest.h>

#include "core/balance.h"
#include "core/diamond_encoding.h"
#include "core/interpolation_error.h"
#include "core/synthetic_fields.h"
#include "core/triangulate.h"
#include "core/validate.h"

namespace diamesh {
namespace {

TEST(ErrorRefinement, CubesStopExactlyWhereTheErrorIsSmall) {
  const int N = 5;
  const ScalarField f = *SampleSynthetic(SyntheticKind::kSphere, 3, N);
  const double eps = 0.002;
  const CubeMesh c = *RefineCubesByError(f, N, eps);
  ASSERT_TRUE(ValidateCubeMesh(c).ok());
  for (const Cube& cube : c.cubes) {
    // Every leaf is within epsilon, or at the finest level.
    EXPECT_TRUE(cube.level == N || CubeError(f, N, cube) <= eps);
    // Its parent was not (or it would not have been split).
    if (cube.level > 0) {
      Cube parent{cube.level - 1, {}};
      for (int k = 0; k < 3; ++k) parent.pos[k] = cube.pos[k] / 2;
      EXPECT_GT(CubeError(f, N, parent), eps);
    }
  }
  const CubeMesh balanced = Balance(c, Connectivity::kEdge);
  const SimplexMesh t = *Triangulate(balanced);
  EXPECT_TRUE(CheckConforming(t).ok());
  EXPECT_GT(balanced.cubes.size(), 8u);
}

TEST(ErrorRefinement, DiamondLeavesAreWithinEpsilon) {
  for (int d = 2; d <= 3; ++d) {
    const int N = d == 2 ? 6 : 4;
    const ScalarField f = *SampleSynthetic(SyntheticKind::kSphere, d, N);
    const double eps = 0.004;
    const DiamondHierarchy h = *RefineDiamondsByError(f, N, eps);
    const DiamondRecords rec = h.Encode();
    for (size_t r = 0; r < rec.size(); ++r) {
      const Diamond dm = *Diamond::FromCentre(d, N, CentreOfKey(d, rec.keys[r]));
      const bool finest = dm.cls() == d - 1 && dm.scale() == 0;
      EXPECT_TRUE(finest || DiamondError(f, N, dm) <= eps) << "record " << r;
    }
    const SimplexMesh m = DecodeToMesh(rec);
    EXPECT_TRUE(CheckConforming(m).ok());
    EXPECT_TRUE(CheckVolume(m).ok());
    EXPECT_GT(h.num_refined(), 10u);
  }
}

}  // namespace
}  // namespace diamesh
