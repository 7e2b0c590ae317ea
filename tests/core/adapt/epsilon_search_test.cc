#include "core/adapt/epsilon_search.h"

#include <gtest/gtest.h>

#include <cstdlib>

#include "core/adapt/interpolation_error.h"
#include "core/field/synthetic_fields.h"

namespace diamesh {
namespace {

TEST(EpsilonSearch, FindsAThresholdWithinOnePercentAndReportsItsCount) {
  for (SyntheticKind kind : {SyntheticKind::kHydrogen, SyntheticKind::kMarschnerLobb}) {
    const int N = 5;
    const ScalarField f = *SampleSynthetic(kind, 3, N);
    const int64_t all = BalancedCubeCount(f, N, 0.0);
    ASSERT_EQ(all, int64_t{1} << (3 * N));  // epsilon 0 splits every cube with error
    int within = 0;
    for (int64_t target : {int64_t{400}, int64_t{3000}, int64_t{9000}}) {
      SCOPED_TRACE(testing::Message() << SyntheticKindName(kind) << " target " << target);
      const EpsilonSearch s = SearchEpsilonForCubes(f, N, target, 40);
      // The reported count is the count at the reported threshold.
      EXPECT_EQ(s.cubes, BalancedCubeCount(f, N, s.epsilon));
      EXPECT_LE(s.evaluations, 40);
      if (s.within) {
        ++within;
        EXPECT_LE(std::abs(s.cubes - target), target / 100);
        EXPECT_TRUE(s.note.empty());
      } else {
        EXPECT_FALSE(s.note.empty());  // |C| jumps over the target
      }
    }
    EXPECT_GE(within, 1) << SyntheticKindName(kind);
  }
}

TEST(EpsilonSearch, CountsDoNotGrowWithEpsilon) {
  const int N = 5;
  const ScalarField f = *SampleSynthetic(SyntheticKind::kHydrogen, 3, N);
  const double top = CubeError(f, N, Cube{});
  int64_t previous = BalancedCubeCount(f, N, 0.0);
  for (double eps = top * 1e-6; eps <= top; eps *= 2) {
    const int64_t n = BalancedCubeCount(f, N, eps);
    EXPECT_LE(n, previous) << "eps " << eps;
    previous = n;
  }
  EXPECT_EQ(BalancedCubeCount(f, N, top), 1);
}

TEST(EpsilonSearch, UnreachableTargetsSayWhy) {
  const int N = 3;
  const ScalarField f = *SampleSynthetic(SyntheticKind::kSphere, 3, N);
  // More cubes than the full grid has: epsilon 0, with a note.
  const EpsilonSearch more = SearchEpsilonForCubes(f, N, 10000, 40);
  EXPECT_EQ(more.epsilon, 0.0);
  EXPECT_EQ(more.cubes, 512);
  EXPECT_FALSE(more.within);
  EXPECT_NE(more.note.find("even epsilon = 0"), std::string::npos) << more.note;
  // |C| jumps from 1 (the root) to at least 8 (its children), so 3 cubes
  // cannot be met within 1%.
  const EpsilonSearch three = SearchEpsilonForCubes(f, N, 3, 40);
  EXPECT_FALSE(three.within);
  EXPECT_NE(three.note.find("no epsilon within 1% of 3 cubes"), std::string::npos)
      << three.note;
  EXPECT_EQ(three.cubes, 1);  // |1 - 3| < |8 - 3|
  // One cube: the root's own error.
  const EpsilonSearch one = SearchEpsilonForCubes(f, N, 1, 40);
  EXPECT_TRUE(one.within);
  EXPECT_EQ(one.cubes, 1);
}

TEST(EpsilonSearch, BadFieldCountsAsMinusOne) {
  const ScalarField f = *SampleSynthetic(SyntheticKind::kSphere, 3, 3);
  EXPECT_EQ(BalancedCubeCount(f, 4, 0.1), -1);  // 9^3 samples are not the 17^3 grid
}

}  // namespace
}  // namespace diamesh
