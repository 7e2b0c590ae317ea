// Tests for core/field/synthetic_fields.h: values at known points, the moving
// 4D sphere, shapes and errors.
#include "core/field/synthetic_fields.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace diamesh {
namespace {

ScalarField Sample(SyntheticKind kind, int d, int N) {
  absl::StatusOr<ScalarField> f = SampleSynthetic(kind, d, N);
  EXPECT_TRUE(f.ok()) << f.status();
  return f.ok() ? *std::move(f) : ScalarField{};
}

TEST(SyntheticFields, ParseNames) {
  for (SyntheticKind k : {SyntheticKind::kSphere, SyntheticKind::kTorus,
                          SyntheticKind::kMarschnerLobb, SyntheticKind::kHydrogen}) {
    EXPECT_EQ(ParseSyntheticKind(SyntheticKindName(k)), k);
  }
  EXPECT_EQ(ParseSyntheticKind("marschner-lobb"), SyntheticKind::kMarschnerLobb);
  EXPECT_FALSE(ParseSyntheticKind("cube"));
}

TEST(SyntheticFields, ShapeIsTheVertexGrid) {
  for (int d = 2; d <= 6; ++d) {
    const int N = d <= 3 ? 4 : 2;
    const ScalarField f = Sample(SyntheticKind::kSphere, d, N);
    ASSERT_EQ(f.dim, d);
    for (int k = 0; k < d; ++k) EXPECT_EQ(f.size[k], (1 << N) + 1);
    EXPECT_EQ(static_cast<int64_t>(f.values.size()), f.SampleCount());
  }
}

TEST(SyntheticFields, SphereDistance) {
  for (int d : {2, 3}) {
    const ScalarField f = Sample(SyntheticKind::kSphere, d, 4);
    EXPECT_FLOAT_EQ(f.at(Point{8, 8, d == 3 ? 8u : 0u}), -0.3f);
    EXPECT_FLOAT_EQ(f.at(Point{}), static_cast<float>(std::sqrt(d * 0.25) - 0.3));
    // (0.75, 0.5, ...) is at distance 0.25 from the centre.
    EXPECT_FLOAT_EQ(f.at(Point{12, 8, d == 3 ? 8u : 0u}), -0.05f);
  }
  const ScalarField f5 = Sample(SyntheticKind::kSphere, 5, 2);  // time in axis 4
  // t = 0.5: centre (0.5, 0.5, 0.5, 0.5).
  EXPECT_FLOAT_EQ(f5.at(Point{2, 2, 2, 2, 2}), -0.3f);
  // t = 0.25: centre x = 0.4, so (0.5, ...) is at distance 0.1.
  EXPECT_FLOAT_EQ(f5.at(Point{2, 2, 2, 2, 1}), -0.2f);
}

TEST(SyntheticFields, FourDimensionalSphereMovesAlongXOverTime) {
  const int N = 5;
  const uint32_t n = (1u << N) + 1, mid = 1u << (N - 1);
  const ScalarField f = Sample(SyntheticKind::kSphere, 4, N);
  // At t = 1/2 the centre is at the domain centre.
  EXPECT_FLOAT_EQ(f.at(Point{mid, mid, mid, mid}), -0.3f);
  // The x of the smallest value on the row through y = z = 0.5 follows
  // 0.3 + 0.4 t.
  double last_x = -1;
  for (uint32_t t = 0; t < n; t += 4) {
    uint32_t best = 0;
    for (uint32_t x = 0; x < n; ++x) {
      if (f.at(Point{x, mid, mid, t}) < f.at(Point{best, mid, mid, t})) best = x;
    }
    const double x = best / double(n - 1), expected = 0.3 + 0.4 * t / double(n - 1);
    EXPECT_NEAR(x, expected, 0.5 / (n - 1) + 1e-9) << "t index " << t;
    EXPECT_GT(x, last_x);
    last_x = x;
    EXPECT_NEAR(f.at(Point{best, mid, mid, t}), -0.3, 0.5 / (n - 1) + 1e-6);
  }
}

TEST(SyntheticFields, Torus) {
  const ScalarField f = Sample(SyntheticKind::kTorus, 3, 4);
  // The domain centre is on the axis: distance R - r = 0.2.
  EXPECT_FLOAT_EQ(f.at(Point{8, 8, 8}), 0.2f);
  // (0.8125, 0.5, 0.5) is 0.0125 off the core circle: inside.
  EXPECT_FLOAT_EQ(f.at(Point{13, 8, 8}), static_cast<float>(0.3125 - 0.3 - 0.1));
  const double x[4] = {0.8, 0.5, 0.5, 0.5};
  EXPECT_NEAR(SyntheticValue(SyntheticKind::kTorus, 4, x), -0.1, 1e-12);
  const double y[2] = {0.5, 0.5};
  EXPECT_NEAR(SyntheticValue(SyntheticKind::kTorus, 2, y), 0.2, 1e-12);
}

TEST(SyntheticFields, MarschnerLobb) {
  const ScalarField f = Sample(SyntheticKind::kMarschnerLobb, 3, 5);
  // Centre: p = 0, rho_r(0) = cos(12 pi) = 1: (1 + 0.25 * 2) / 2.5.
  EXPECT_FLOAT_EQ(f.at(Point{16, 16, 16}), 0.6f);
  // Top face centre: z = 1: sin(pi/2) = 1: (0 + 0.5) / 2.5 = 0.2.
  EXPECT_FLOAT_EQ(f.at(Point{16, 16, 32}), 0.2f);
  EXPECT_GE(f.range().min, 0.0f);
  EXPECT_LE(f.range().max, 1.0f);
  EXPECT_GT(f.range().max, 0.9f);
}

TEST(SyntheticFields, HydrogenOrbital) {
  // Maximum 1 on the z axis at 6 Bohr radii (z = 0.5 + 6 / 40).
  const double top[3] = {0.5, 0.5, 0.65};
  EXPECT_NEAR(SyntheticValue(SyntheticKind::kHydrogen, 3, top), 1.0, 1e-12);
  // In the xy plane at the same radius: (3 cos^2 - 1)^2 = 1 instead of 4.
  const double ring[3] = {0.65, 0.5, 0.5};
  EXPECT_NEAR(SyntheticValue(SyntheticKind::kHydrogen, 3, ring), 0.25, 1e-12);
  // The nodal cone 3 cos^2 = 1 has density 0.
  const double r = 0.1, c = 1 / std::sqrt(3.0);
  const double cone[3] = {0.5 + r * std::sqrt(1 - c * c), 0.5, 0.5 + r * c};
  EXPECT_NEAR(SyntheticValue(SyntheticKind::kHydrogen, 3, cone), 0.0, 1e-12);
  const ScalarField f = Sample(SyntheticKind::kHydrogen, 3, 5);
  EXPECT_EQ(f.at(Point{16, 16, 16}), 0.0f);  // the nucleus
  EXPECT_GE(f.range().min, 0.0f);
  EXPECT_LE(f.range().max, 1.0f);
  EXPECT_GT(f.range().max, 0.5f);
}

TEST(SyntheticFields, Errors) {
  absl::StatusOr<ScalarField> f = SampleSynthetic(SyntheticKind::kMarschnerLobb, 2, 4);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.status().message(), "the marschner-lobb field is defined in 3D only, not in 2D");
  f = SampleSynthetic(SyntheticKind::kHydrogen, 4, 2);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.status().message(), "the hydrogen field is defined in 3D only, not in 4D");
  f = SampleSynthetic(SyntheticKind::kSphere, 3, 10);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.status().message(),
            "the sphere field: a grid of level 10 in dimension 3 (1025^3 samples) exceeds "
            "the maximum of 268435456 samples");
  f = SampleSynthetic(SyntheticKind::kSphere, 2, 13);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.status().message(),
            "the sphere field: grid level 13 has 8193 samples per axis, more than the "
            "maximum of 4097");
  f = SampleSynthetic(SyntheticKind::kTorus, 7, 1);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.status().message(), "the torus field: dimension 7 is not in [2, 6]");
  f = SampleSynthetic(SyntheticKind::kTorus, 3, -1);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.status().message(), "the torus field: grid level -1 is not in [0, 19] for "
                                  "dimension 3");
}

}  // namespace
}  // namespace diamesh
