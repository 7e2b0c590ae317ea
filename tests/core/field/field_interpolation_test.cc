// InterpolateField and FieldAtVertices: exact at samples, exact for affine
// fields, the average of the surrounding samples at half-way points.
#include "core/field/field_interpolation.h"

#include <cmath>
#include <random>

#include "core/field/grid_sampling.h"
#include "gtest/gtest.h"

namespace diamesh {
namespace {

// A field on the (2^N + 1)^d grid with values from f(index point).
template <typename F>
ScalarField Grid(int d, int N, F&& f) {
  std::array<int64_t, kMaxDim> size{1, 1, 1, 1, 1, 1};
  for (int k = 0; k < d; ++k) size[k] = (int64_t{1} << N) + 1;
  ScalarField field = *MakeScalarField(d, size);
  for (int64_t i = 0; i < field.SampleCount(); ++i) {
    Point p{};
    int64_t r = i;
    for (int k = 0; k < d; ++k) {
      p[k] = static_cast<uint32_t>(r % size[k]);
      r /= size[k];
    }
    field.values[i] = static_cast<float>(f(p));
  }
  return field;
}

TEST(FieldInterpolationTest, ExactAtSamplesAndForAffineFields) {
  std::mt19937 rng(7);
  for (int d = 2; d <= 4; ++d) {
    const int N = 3;
    const ScalarField field = Grid(d, N, [&](const Point& p) {
      double v = 1;
      for (int k = 0; k < d; ++k) v += (k + 1) * double(p[k]);
      return v;
    });
    ASSERT_TRUE(CheckVertexGrid(field, N).ok());
    std::uniform_real_distribution<double> u(0, 1);
    for (int t = 0; t < 200; ++t) {
      double x[kMaxDim];
      double expected = 1;
      for (int k = 0; k < d; ++k) {
        x[k] = u(rng);
        expected += (k + 1) * x[k] * 8;
      }
      EXPECT_NEAR(InterpolateField(field, N, x), expected, 1e-9) << "d=" << d;
    }
  }
}

TEST(FieldInterpolationTest, HalfWayPointsAverageTheirSamples) {
  const int d = 3, N = 2;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1, 1);
  const ScalarField field = Grid(d, N, [&](const Point&) { return u(rng); });
  // The centre of the cell [1,2]^3 (in grid units) averages its 8 corners.
  double sum = 0;
  for (unsigned c = 0; c < 8; ++c) {
    Point p{};
    for (int k = 0; k < d; ++k) p[k] = 1 + ((c >> k) & 1u);
    sum += field.at(p);
  }
  const double x[3] = {1.5 / 4, 1.5 / 4, 1.5 / 4};
  EXPECT_NEAR(InterpolateField(field, N, x), sum / 8, 1e-6);
  // A face centre averages 4, a corner is the sample itself; outside clamps.
  const double corner[3] = {0.25, 0.5, 1.0}, outside[3] = {-1.0, 0.5, 7.0};
  EXPECT_EQ(InterpolateField(field, N, corner), field.at(Point{1, 2, 4}));
  EXPECT_EQ(InterpolateField(field, N, outside), field.at(Point{0, 2, 4}));
}

// The integer form agrees with the floating one at every point of grids
// N to N+2 (random fields, d = 2..4), and is the sample itself on grid N.
TEST(FieldInterpolationTest, FieldAtGridPointMatchesInterpolateField) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> value(-5, 5);
  for (int d = 2; d <= 4; ++d) {
    const int N = 2;
    const ScalarField field = Grid(d, N, [&](const Point&) { return value(rng); });
    for (int grid = N; grid <= N + 2; ++grid) {
      const uint32_t side = uint32_t{1} << grid;
      std::uniform_int_distribution<uint32_t> coord(0, side);
      for (int trial = 0; trial < 300; ++trial) {
        Point p{};
        double x[kMaxDim];
        for (int k = 0; k < d; ++k) {
          p[k] = coord(rng);
          x[k] = std::ldexp(double(p[k]), -grid);
        }
        const double got = FieldAtGridPoint(field, N, grid, p);
        ASSERT_NEAR(got, InterpolateField(field, N, x), 1e-12) << "d " << d << " grid " << grid;
        if (grid == N) {
          ASSERT_EQ(got, field.at(p));
        }
      }
    }
  }
}

TEST(FieldInterpolationTest, FieldAtVerticesUsesTheMeshGrid) {
  const int d = 2, N = 2;
  const ScalarField field = Grid(d, N, [](const Point& p) { return p[0] + 10.0 * p[1]; });
  SimplexMesh mesh;
  mesh.dim = 2;
  mesh.grid = 3;                    // one level finer than the field
  mesh.coords = {0, 0, 8, 8, 3, 5};  // (0,0), (1,1), (3/8, 5/8)
  const std::vector<float> v = FieldAtVertices(field, N, mesh);
  ASSERT_EQ(v.size(), 3u);
  EXPECT_FLOAT_EQ(v[0], 0);
  EXPECT_FLOAT_EQ(v[1], 44);
  EXPECT_FLOAT_EQ(v[2], 1.5 + 25);
}

}  // namespace
}  // namespace diamesh
