// Tests for core/adapt/interpolation_error.h against a brute-force reference:
// barycentric coordinates by solving a linear system, over every sample of
// the grid, for the simplices of the cube's 0-diamond (diamond.h).
#include "core/adapt/interpolation_error.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "core/cubes/cube_mesh_generators.h"
#include "core/field/grid_sampling.h"
#include "core/field/synthetic_fields.h"

namespace diamesh {
namespace {

ScalarField Field(int d, int N, const std::function<double(const Point&)>& fn) {
  std::array<int64_t, kMaxDim> size{1, 1, 1, 1, 1, 1};
  for (int k = 0; k < d; ++k) size[k] = (int64_t{1} << N) + 1;
  absl::StatusOr<ScalarField> f = MakeScalarField(d, size);
  EXPECT_TRUE(f.ok()) << f.status();
  Point p{};
  for (float& v : f->values) {
    v = static_cast<float>(fn(p));
    int k = 0;
    while (k < d && ++p[k] == size[k]) p[k++] = 0;
  }
  return *std::move(f);
}

ScalarField RandomField(int d, int N, uint64_t seed) {
  return Field(d, N, [&](const Point& p) {
    return static_cast<double>(Mix64(PackPoint(d, p) ^ seed) % 1000) / 100.0;
  });
}

// Barycentric coordinates of p in simplex s by Gaussian elimination.
// Returns false if p is outside (with a small tolerance).
bool Barycentric(int d, const std::array<std::array<double, kMaxDim>, kMaxDim + 1>& s,
                 const Point& p, double* lambda) {
  double a[kMaxDim][kMaxDim + 1];
  for (int k = 0; k < d; ++k) {
    for (int j = 0; j < d; ++j) a[k][j] = s[j + 1][k] - s[0][k];
    a[k][d] = p[k] - s[0][k];
  }
  for (int c = 0; c < d; ++c) {
    int piv = c;
    for (int r = c + 1; r < d; ++r) {
      if (std::abs(a[r][c]) > std::abs(a[piv][c])) piv = r;
    }
    std::swap(a[c], a[piv]);
    for (int r = 0; r < d; ++r) {
      if (r == c) continue;
      const double m = a[r][c] / a[c][c];
      for (int j = c; j <= d; ++j) a[r][j] -= m * a[c][j];
    }
  }
  double sum = 0;
  for (int j = 0; j < d; ++j) {
    lambda[j + 1] = a[j][d] / a[j][j];
    sum += lambda[j + 1];
  }
  lambda[0] = 1 - sum;
  for (int j = 0; j <= d; ++j) {
    if (lambda[j] < -1e-9) return false;
  }
  return true;
}

using Simplex = std::array<std::array<double, kMaxDim>, kMaxDim + 1>;

// The maximum error over the samples of the field in the union of the
// simplices (in field coordinates): every sample of their bounding box is
// tried against every simplex.
double BruteForce(const ScalarField& f, const std::vector<Simplex>& simplices) {
  const int d = f.dim;
  Point lo{}, hi{};
  for (int k = 0; k < d; ++k) {
    double a = 1e300, b = -1e300;
    for (const Simplex& s : simplices) {
      for (int j = 0; j <= d; ++j) {
        a = std::min(a, s[j][k]);
        b = std::max(b, s[j][k]);
      }
    }
    lo[k] = static_cast<uint32_t>(std::lround(a));
    hi[k] = static_cast<uint32_t>(std::lround(b));
  }
  double err = 0;
  Point p = lo;
  for (;;) {
    for (const Simplex& s : simplices) {
      double lambda[kMaxDim + 1];
      if (!Barycentric(d, s, p, lambda)) continue;
      double g = 0;
      for (int j = 0; j <= d; ++j) {
        Point v{};
        for (int k = 0; k < d; ++k) v[k] = static_cast<uint32_t>(std::lround(s[j][k]));
        g += lambda[j] * f.at(v);
      }
      err = std::max(err, std::abs(f.at(p) - g));
    }
    int k = 0;
    while (k < d && ++p[k] > hi[k]) {
      p[k] = lo[k];
      ++k;
    }
    if (k == d) break;
  }
  return err;
}

std::vector<Simplex> ToSimplices(int d, const std::vector<SimplexPoints>& in, double scale) {
  std::vector<Simplex> out;
  for (const SimplexPoints& s : in) {
    Simplex t{};
    for (int j = 0; j <= d; ++j) {
      for (int k = 0; k < d; ++k) t[j][k] = s[j][k] * scale;
    }
    out.push_back(t);
  }
  return out;
}

// The cube's simplices: its 0-diamond on grid N + 1, halved onto grid N.
std::vector<Simplex> CubeSimplices(int d, int N, const Cube& c) {
  Point centre{};
  for (int k = 0; k < d; ++k) centre[k] = (2 * c.pos[k] + 1) << (N - c.level);
  const std::optional<Diamond> dm = Diamond::FromCentre(d, N + 1, centre);
  EXPECT_TRUE(dm);
  EXPECT_EQ(dm->cls(), 0);
  return ToSimplices(d, dm->Simplices(), 0.5);
}

Cube RandomCube(int d, int level, uint64_t r) {
  Cube c;
  c.level = level;
  for (int k = 0; k < d; ++k) c.pos[k] = static_cast<uint32_t>(Mix64(r + k) % (1u << level));
  return c;
}

std::vector<Diamond> AllDiamonds(int d, int N) {
  std::vector<Diamond> out;
  Point p{};
  const uint32_t n = (1u << N) + 1;
  for (;;) {
    if (std::optional<Diamond> dm = Diamond::FromCentre(d, N, p)) out.push_back(*dm);
    int k = 0;
    while (k < d && ++p[k] == n) p[k++] = 0;
    if (k == d) break;
  }
  return out;
}

TEST(InterpolationError, LinearFieldHasNoError) {
  for (int d = 2; d <= 4; ++d) {
    const int N = d == 4 ? 3 : 4;
    const ScalarField f = Field(d, N, [](const Point& p) {
      return 3.0 * p[0] - 2.0 * p[1] + p[2] + 0.5 * p[3] + 5;
    });
    for (int L = 0; L <= N; ++L) {
      for (uint64_t r = 0; r < 20; ++r) {
        EXPECT_EQ(CubeError(f, N, RandomCube(d, L, r * 77 + L)), 0.0) << d << " " << L;
      }
    }
    for (const Diamond& dm : AllDiamonds(d, N)) {
      ASSERT_EQ(DiamondError(f, N, dm), 0.0) << d;
    }
  }
}

TEST(InterpolationError, FinestCubesHaveNoError) {
  for (int d = 2; d <= 4; ++d) {
    const int N = 3;
    const ScalarField f = RandomField(d, N, 5);
    for (uint64_t r = 0; r < 50; ++r) EXPECT_EQ(CubeError(f, N, RandomCube(d, N, r)), 0.0);
  }
}

TEST(InterpolationError, QuadraticFieldHasError) {
  // f = x^2 on the grid: the error at the middle of an edge of length h is
  // h^2 / 4.
  const int N = 4;
  const ScalarField f = Field(3, N, [](const Point& p) { return double(p[0]) * p[0]; });
  for (int L = 0; L < N; ++L) {
    const double h = std::ldexp(1.0, N - L);
    EXPECT_DOUBLE_EQ(CubeError(f, N, RandomCube(3, L, 9)), h * h / 4) << L;
  }
  EXPECT_EQ(CubeError(f, N, RandomCube(3, N, 9)), 0.0);
  const ValueRange range = f.range();
  EXPECT_EQ(range.min, 0);
  EXPECT_EQ(range.max, 256);
  EXPECT_DOUBLE_EQ(ErrorFraction(64, range), 0.25);
  EXPECT_EQ(ErrorFraction(1, ValueRange{2, 2}), 0.0);
}

class BruteForceTest : public ::testing::TestWithParam<int> {};

// Grid levels and sampling strides that keep the reference fast.
int CubeGridLevel(int d) { return d <= 3 ? 4 : 7 - d; }
int DiamondGridLevel(int d) { return d <= 3 ? 3 : d == 6 ? 1 : 2; }
// How many diamonds of each class to check (all of them in 2D and 3D).
size_t DiamondsPerClass(int d) { return d <= 3 ? 1000000 : d == 4 ? 60 : 4; }

TEST_P(BruteForceTest, CubesMatchTheReference) {
  const int d = GetParam();
  const int N = CubeGridLevel(d);
  const ScalarField f = RandomField(d, N, 11);
  for (int L = 0; L < N; ++L) {
    for (uint64_t r = 0; r < (d <= 3 ? 12 : 3); ++r) {
      const Cube c = RandomCube(d, L, r * 1000 + L);
      const std::vector<Simplex> simplices = CubeSimplices(d, N, c);
      ASSERT_EQ(static_cast<int64_t>(simplices.size()), Factorial(d));
      const double ref = BruteForce(f, simplices);
      EXPECT_NEAR(CubeError(f, N, c), ref, 1e-5) << CubeToString(d, c);
      EXPECT_GT(ref, 0);
      // The interpolant at every sample of the cube, by the closed form.
      const uint32_t h = 1u << (N - L);
      Point p{};
      for (;;) {
        Point q{};
        for (int k = 0; k < d; ++k) q[k] = c.pos[k] * h + p[k];
        double g = -1;
        for (const Simplex& s : simplices) {
          double lambda[kMaxDim + 1];
          if (!Barycentric(d, s, q, lambda)) continue;
          g = 0;
          for (int j = 0; j <= d; ++j) {
            Point v{};
            for (int k = 0; k < d; ++k) v[k] = static_cast<uint32_t>(std::lround(s[j][k]));
            g += lambda[j] * f.at(v);
          }
          break;
        }
        ASSERT_GE(g, 0);
        ASSERT_NEAR(CubeInterpolate(f, N, c, q), g, 1e-5);
        int k = 0;
        while (k < d && ++p[k] > h) p[k++] = 0;
        if (k == d) break;
      }
    }
  }
}

TEST_P(BruteForceTest, DiamondsMatchTheReference) {
  const int d = GetParam();
  const int N = DiamondGridLevel(d);
  const ScalarField f = RandomField(d, N, 23);
  std::vector<std::vector<Diamond>> by_class(d);
  for (const Diamond& dm : AllDiamonds(d, N)) by_class[dm.cls()].push_back(dm);
  int checked = 0;
  for (int i = 0; i < d; ++i) {
    ASSERT_FALSE(by_class[i].empty()) << "class " << i;
    const size_t step = std::max<size_t>(1, by_class[i].size() / DiamondsPerClass(d));
    for (size_t j = 0; j < by_class[i].size(); j += step) {
      const Diamond& dm = by_class[i][j];
      const double ref = BruteForce(f, ToSimplices(d, dm.Simplices(), 1.0));
      ASSERT_NEAR(DiamondError(f, N, dm), ref, 1e-5)
          << "centre " << PackPoint(d, dm.centre()) << " class " << dm.cls();
      ++checked;
    }
  }
  EXPECT_GT(checked, 10);
}

// Diamonds of scale >= 3 have simplices whose rows span more than 8
// samples, which take SimplexError's interval (division) path; the small
// ones above take its point-by-point path.
TEST_P(BruteForceTest, LargeDiamondsMatchTheReference) {
  const int d = GetParam();
  if (d > 4) GTEST_SKIP() << "the brute-force reference is too slow on 17^5 samples";
  const int N = d == 4 ? 4 : 5;
  const ScalarField f = RandomField(d, N, 29);
  std::vector<Diamond> large;
  for (const Diamond& dm : AllDiamonds(d, N)) {
    if (dm.cls() > 0 && dm.scale() >= 3) large.push_back(dm);
  }
  ASSERT_FALSE(large.empty());
  const size_t step = std::max<size_t>(1, large.size() / (d == 4 ? 4 : 40));
  int long_rows = 0;
  for (size_t j = 0; j < large.size(); j += step) {
    const Diamond& dm = large[j];
    const std::vector<SimplexPoints> simplices = dm.Simplices();
    for (const SimplexPoints& s : simplices) {
      uint32_t lo = s[0][0], hi = s[0][0];
      for (int v = 1; v <= d; ++v) {
        lo = std::min(lo, s[v][0]);
        hi = std::max(hi, s[v][0]);
      }
      long_rows += hi - lo > 8;
    }
    const double ref = BruteForce(f, ToSimplices(d, simplices, 1.0));
    ASSERT_NEAR(DiamondError(f, N, dm), ref, 1e-5)
        << "centre " << PackPoint(d, dm.centre()) << " class " << dm.cls();
  }
  EXPECT_GT(long_rows, 0);
}

TEST_P(BruteForceTest, ClassZeroDiamondIsItsCube) {
  const int d = GetParam();
  const int N = DiamondGridLevel(d);
  const ScalarField f = RandomField(d, N, 3);
  for (const Diamond& dm : AllDiamonds(d, N)) {
    if (dm.cls() != 0) continue;
    Cube c;
    c.level = dm.cube_level();
    for (int k = 0; k < d; ++k) c.pos[k] = (dm.centre()[k] >> (dm.scale() + 1));
    EXPECT_EQ(DiamondError(f, N, dm), CubeError(f, N, c));
  }
}

INSTANTIATE_TEST_SUITE_P(Dims, BruteForceTest, ::testing::Values(2, 3, 4, 5, 6));

TEST(InterpolationError, StopAbove) {
  const ScalarField f = RandomField(3, 4, 1);
  const Cube root{};
  const double full = CubeError(f, 4, root);
  const double early = CubeError(f, 4, root, full / 2);
  EXPECT_GT(early, full / 2);
  EXPECT_LE(early, full);
  EXPECT_EQ(CubeError(f, 4, root, full), full);
  const Diamond dm = *Diamond::FromCentre(3, 4, Point{8, 8, 4});
  ASSERT_GT(dm.cls(), 0);
  const double dfull = DiamondError(f, 4, dm);
  const double dearly = DiamondError(f, 4, dm, dfull / 2);
  EXPECT_GT(dearly, dfull / 2);
  EXPECT_LE(dearly, dfull);
}

TEST(InterpolationError, TopDownRefinementOfA129CubedField) {
  // Every cube of every level of a 129^3 field: the work of a top-down
  // refinement without early stops.
  absl::StatusOr<ScalarField> f = SampleSynthetic(SyntheticKind::kHydrogen, 3, 7);
  ASSERT_TRUE(f.ok());
  double at_level[8] = {};
  for (int L = 0; L <= 7; ++L) {
    const uint32_t n = 1u << L;
    for (uint32_t z = 0; z < n; ++z) {
      for (uint32_t y = 0; y < n; ++y) {
        for (uint32_t x = 0; x < n; ++x) {
          at_level[L] = std::max(at_level[L], CubeError(*f, 7, Cube{L, Point{x, y, z}}));
        }
      }
    }
  }
  EXPECT_EQ(at_level[7], 0.0);
  EXPECT_GT(at_level[6], 0.0);
  EXPECT_GT(at_level[0], at_level[6]);
}

}  // namespace
}  // namespace diamesh
