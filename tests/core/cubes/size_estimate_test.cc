// The size estimates against the meshes the steps actually build.
#include "core/cubes/size_estimate.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>

#include "core/bisection/triangulate.h"
#include "core/cubes/balance.h"
#include "core/cubes/cube_mesh_generators.h"
#include "core/validate/validate.h"

namespace diamesh {
namespace {

constexpr GeneratorKind kKinds[] = {GeneratorKind::kUniform, GeneratorKind::kSphere,
                                    GeneratorKind::kPoint, GeneratorKind::kRandom};

// The levels at which every generator stays below ~2e5 cubes in dim d.
int SmallTop(int d) { return d == 2 ? 8 : d == 3 ? 5 : d == 4 ? 4 : 3; }

CubeMesh Generate(int d, GeneratorKind kind, int level, uint64_t seed) {
  absl::StatusOr<CubeMesh> m = GenerateCubeMesh(d, kind, level, seed);
  EXPECT_TRUE(m.ok()) << m.status();
  return m.ok() ? *m : CubeMesh{d, {}};
}

TEST(EstimateGeneratedCubes, ExactKindsMatchTheGeneratorAndBoundsHold) {
  for (int d = kMinDim; d <= kMaxDim; ++d) {
    for (int level = 0; level <= SmallTop(d); ++level) {
      for (GeneratorKind kind : kKinds) {
        for (uint64_t seed : {1, 2, 7, 12345}) {
          const uint64_t actual = Generate(d, kind, level, seed).cubes.size();
          const CountEstimate e = EstimateGeneratedCubes(d, kind, level, seed);
          SCOPED_TRACE(testing::Message() << "d " << d << " level " << level << " kind "
                                          << static_cast<int>(kind) << " seed " << seed);
          EXPECT_NE(e.kind, CountEstimate::kAtLeast);
          if (e.kind == CountEstimate::kExact) {
            EXPECT_EQ(e.count, actual);
          } else {
            EXPECT_GE(e.count, actual);
          }
          if (kind == GeneratorKind::kUniform || kind == GeneratorKind::kPoint) {
            EXPECT_EQ(e.kind, CountEstimate::kExact);
          }
          EXPECT_EQ(CountGeneratedCubes(d, kind, level, seed, actual), actual);
        }
      }
    }
  }
}

TEST(EstimateGeneratedCubes, PointIsExactAtTheFinestLevels) {
  for (int d = kMinDim; d <= kMaxDim; ++d) {
    for (uint64_t seed : {1, 3, 99}) {
      const uint64_t actual = Generate(d, GeneratorKind::kPoint, MaxLevel(d), seed).cubes.size();
      const CountEstimate e = EstimateGeneratedCubes(d, GeneratorKind::kPoint, MaxLevel(d), seed);
      EXPECT_EQ(e.count, actual) << "d " << d << " seed " << seed;
    }
  }
}

TEST(EstimateGeneratedCubes, SphereBoundIsWithinASmallFactor) {
  // An upper bound that refused meshes many times smaller than the limit
  // would be useless: within 8x at the levels tested, in every dimension.
  for (int d = kMinDim; d <= kMaxDim; ++d) {
    const int level = SmallTop(d);
    const uint64_t actual = Generate(d, GeneratorKind::kSphere, level, 1).cubes.size();
    const CountEstimate e = EstimateGeneratedCubes(d, GeneratorKind::kSphere, level);
    EXPECT_LE(e.count, 8 * actual) << "d " << d;
  }
}

TEST(GeneratedCubesLowerBound, NeverExceedsTheGeneratedCount) {
  for (int d = kMinDim; d <= kMaxDim; ++d) {
    for (int level = 0; level <= SmallTop(d); ++level) {
      for (GeneratorKind kind : {GeneratorKind::kUniform, GeneratorKind::kSphere,
                                 GeneratorKind::kPoint, GeneratorKind::kRandom}) {
        const uint64_t actual = Generate(d, kind, level, 1).cubes.size();
        EXPECT_LE(GeneratedCubesLowerBound(d, kind, level, 1), actual)
            << "d " << d << " level " << level << " kind " << static_cast<int>(kind);
      }
    }
    // The sphere's bound grows as 2^((d-1) L): far past any memory at the
    // finest level, where it lets generate refuse without counting.
    EXPECT_GT(GeneratedCubesLowerBound(d, GeneratorKind::kSphere, MaxLevel(d)), uint64_t{1} << 28)
        << "d " << d;
  }
}

TEST(EstimateGeneratedCubes, TheFinestUniformLevelsAreExactWithoutOverflow) {
  for (int d = kMinDim; d <= kMaxDim; ++d) {
    const CountEstimate e = EstimateGeneratedCubes(d, GeneratorKind::kUniform, MaxLevel(d));
    EXPECT_EQ(e.count, uint64_t{1} << (d * MaxLevel(d))) << d;
    EXPECT_EQ(e.kind, CountEstimate::kExact);
    // The sphere's bound is below the uniform count and does not wrap.
    const CountEstimate s = EstimateGeneratedCubes(d, GeneratorKind::kSphere, MaxLevel(d));
    EXPECT_LE(s.count, e.count) << d;
    EXPECT_GT(s.count, uint64_t{1} << ((d - 1) * MaxLevel(d))) << d;
  }
}

TEST(CountGeneratedCubes, StopsPastTheLimit) {
  for (int d = kMinDim; d <= kMaxDim; ++d) {
    for (GeneratorKind kind : kKinds) {
      const int level = SmallTop(d);
      const uint64_t actual = Generate(d, kind, level, 5).cubes.size();
      if (actual < 2) continue;
      const uint64_t stop = actual / 2;
      const uint64_t got = CountGeneratedCubes(d, kind, level, 5, stop);
      EXPECT_GT(got, stop);
      // One split past the limit at most.
      EXPECT_LE(got, stop + (uint64_t{1} << d)) << d;
    }
  }
  // At the finest level of 3D, where the mesh itself could not be made.
  const uint64_t limit = 1'000'000;
  EXPECT_GT(CountGeneratedCubes(3, GeneratorKind::kRandom, 19, 1, limit), limit);
}

TEST(SimplexCountBound, BoundsTheTriangulation) {
  for (int d = kMinDim; d <= 4; ++d) {
    for (uint64_t seed : {1, 2}) {
      const CubeMesh c = Balance(Generate(d, GeneratorKind::kRandom, SmallTop(d) - 1, seed),
                                 Connectivity::kEdge);
      absl::StatusOr<SimplexMesh> m = Triangulate(c);
      ASSERT_TRUE(m.ok()) << m.status();
      EXPECT_GE(SimplexCountBound(d, c.cubes.size()), m->num_simplices());
      EXPECT_EQ(ClosedFormSimplexCount(c), static_cast<int64_t>(m->num_simplices()));
    }
  }
}

TEST(Saturating, DoesNotWrap) {
  constexpr uint64_t kMax = std::numeric_limits<uint64_t>::max();
  EXPECT_EQ(SaturatingMul(uint64_t{1} << 40, uint64_t{1} << 30), kMax);
  EXPECT_EQ(SaturatingMul(3, 5), 15u);
  EXPECT_EQ(SaturatingAdd(kMax - 1, 2), kMax);
  EXPECT_EQ(SimplexCountBound(6, kMax / 2), kMax);
}

}  // namespace
}  // namespace diamesh
