#include "core/adapt/error_refinement.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "core/adapt/interpolation_error.h"
#include "core/bisection/triangulate.h"
#include "core/cubes/balance.h"
#include "core/cubes/cube_mesh_generators.h"
#include "core/encoding/diamond_encoding.h"
#include "core/field/synthetic_fields.h"
#include "core/validate/validate.h"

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
    const double eps = d == 2 ? 0.0005 : 0.004;  // both reach some level-N cells
    const DiamondHierarchy h = *RefineDiamondsByError(f, N, eps);
    ASSERT_EQ(h.grid(), N + 1);  // the samples are the even points
    const DiamondRecords rec = h.Encode();
    int finest = 0;
    for (size_t r = 0; r < rec.size(); ++r) {
      const Diamond dm = *Diamond::FromCentre(d, h.grid(), CentreOfKey(d, rec.keys[r]));
      if (dm.scale() == 0) {
        // A level-N cell, reached by refining a finest diamond of grid N.
        EXPECT_EQ(dm.cls(), 0) << "record " << r;
        ++finest;
        continue;
      }
      EXPECT_LE(DiamondError(f, N, dm), eps) << "record " << r;
    }
    EXPECT_GT(finest, 0) << "d=" << d;
    for (const Point& c : h.RefinedCentres()) {
      const Diamond dm = *Diamond::FromCentre(d, h.grid(), c);
      EXPECT_GE(dm.scale(), 1);  // centred at a sample
    }
    const SimplexMesh m = DecodeToMesh(rec);
    EXPECT_TRUE(CheckConforming(m).ok());
    EXPECT_TRUE(CheckOrientation(m).ok());
    EXPECT_TRUE(CheckVolume(m).ok());
    for (uint32_t x : m.coords) EXPECT_EQ(x % 2, 0u);  // every vertex a sample
    EXPECT_GT(h.num_refined(), 10u);
  }
}

// On grid N + 1, a diamond of scale >= 1 has the error of the grid-N one at
// half its coordinates, and a level-N cell (scale 0) has none.
TEST(ErrorRefinement, FinerGridErrorMatchesTheSampleGrid) {
  const int d = 3, N = 3;
  const ScalarField f = *SampleSynthetic(SyntheticKind::kMarschnerLobb, d, N);
  const uint32_t top = 1u << (N + 1);
  int compared = 0;
  Point c{};
  for (c[2] = 0; c[2] <= top; ++c[2]) {
    for (c[1] = 0; c[1] <= top; ++c[1]) {
      for (c[0] = 0; c[0] <= top; ++c[0]) {
        const auto fine = Diamond::FromCentre(d, N + 1, c);
        if (!fine) continue;
        if (fine->scale() == 0) {
          if (fine->cls() == 0) {
            EXPECT_EQ(DiamondError(f, N, *fine), 0.0);
          }
          continue;
        }
        const Point h{c[0] / 2, c[1] / 2, c[2] / 2};
        const Diamond coarse = *Diamond::FromCentre(d, N, h);
        EXPECT_EQ(coarse.cls(), fine->cls());
        EXPECT_EQ(coarse.scale(), fine->scale() - 1);
        EXPECT_EQ(DiamondError(f, N, *fine), DiamondError(f, N, coarse));
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 500);
}

// Sorted vertex sets of every simplex: the mesh as a set, whatever the
// vertex numbering and the order within a simplex.
std::vector<std::vector<Point>> SimplexSet(const SimplexMesh& m) {
  std::vector<std::vector<Point>> out;
  for (size_t t = 0; t < m.num_simplices(); ++t) {
    std::vector<Point> s;
    for (int v = 0; v <= m.dim; ++v) s.push_back(m.vertex(m.simplex(t)[v]));
    std::sort(s.begin(), s.end());
    out.push_back(std::move(s));
  }
  std::sort(out.begin(), out.end());
  return out;
}

// At epsilon = 0 on a field with no linear patch, Sigma_d is refined as far
// as the samples allow: every level-N cell split into its d! Kuhn
// simplices, the triangulation of the uniform level-N cube mesh.
TEST(ErrorRefinement, SigmaDAtZeroIsTheUniformFinestTriangulation) {
  for (int d = 2; d <= 6; ++d) {
    const int N = d == 2 ? 4 : (d == 3 ? 3 : (d == 4 ? 2 : 1));
    const int64_t side = (int64_t{1} << N) + 1;
    std::array<int64_t, kMaxDim> size{1, 1, 1, 1, 1, 1};
    for (int k = 0; k < d; ++k) size[k] = side;
    ScalarField f = *MakeScalarField(d, size);
    std::mt19937 rng(1000 + d);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (float& v : f.values) v = u(rng);
    const DiamondHierarchy h = *RefineDiamondsByError(f, N, 0.0);
    const SimplexMesh sigma_d = DecodeToMesh(h.Encode());
    const SimplexMesh uniform = *Triangulate(*GenerateCubeMesh(d, GeneratorKind::kUniform, N));
    ASSERT_EQ(sigma_d.grid, uniform.grid) << "d=" << d;
    EXPECT_EQ(static_cast<int64_t>(sigma_d.num_vertices()), f.SampleCount()) << "d=" << d;
    EXPECT_EQ(sigma_d.num_simplices(),
              static_cast<size_t>(Factorial(d)) << (d * N)) << "d=" << d;
    EXPECT_TRUE(SimplexSet(sigma_d) == SimplexSet(uniform)) << "d=" << d;
    EXPECT_TRUE(CheckOrientation(sigma_d).ok()) << "d=" << d;
    EXPECT_TRUE(CheckVolume(sigma_d).ok()) << "d=" << d;
  }
}

TEST(ErrorRefinement, SigmaDRefusesGridsBeyondTheLimit) {
  for (int d = 2; d <= 6; ++d) {
    // N + 1 = MaxGridLevel(d) + 1 would not fit the packed points; the
    // check refuses before it looks at the (small) field.
    ScalarField f = *SampleSynthetic(SyntheticKind::kSphere, d, 1);
    const absl::StatusOr<DiamondHierarchy> h = RefineDiamondsByError(f, MaxLevel(d) + 1, 0.0);
    EXPECT_EQ(h.status().code(), absl::StatusCode::kInvalidArgument) << "d=" << d;
  }
}

}  // namespace
}  // namespace diamesh
