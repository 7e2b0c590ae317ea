// Tests for core/field/grid_sampling.h: the level rule of Table 1, placement
// without resampling, and the padding modes.
#include "core/field/grid_sampling.h"

#include <gtest/gtest.h>

#include <string>

namespace diamesh {
namespace {

ScalarField Field(int d, std::array<int64_t, kMaxDim> size) {
  absl::StatusOr<ScalarField> f = MakeScalarField(d, size);
  EXPECT_TRUE(f.ok()) << f.status();
  // value = 1 + index, so every sample is distinct and positive.
  for (size_t i = 0; i < f->values.size(); ++i) f->values[i] = 1.0f + i;
  return *std::move(f);
}

TEST(GridSampling, LevelRule) {
  EXPECT_EQ(VertexGridLevelFor(1), 0);
  EXPECT_EQ(VertexGridLevelFor(2), 0);
  EXPECT_EQ(VertexGridLevelFor(3), 1);
  EXPECT_EQ(VertexGridLevelFor(41), 6);
  EXPECT_EQ(VertexGridLevelFor(64), 6);
  EXPECT_EQ(VertexGridLevelFor(65), 6);
  EXPECT_EQ(VertexGridLevelFor(66), 7);
  EXPECT_EQ(VertexGridLevelFor(128), 7);
  EXPECT_EQ(VertexGridLevelFor(256), 8);
  EXPECT_EQ(VertexGridLevelFor(257), 8);
  EXPECT_EQ(VertexGridLevelFor(258), 9);
  EXPECT_EQ(VertexGridLevelFor(4097), 12);
}

TEST(GridSampling, Fuel64CubedGoesToLevel6) {
  const ScalarField v = Field(3, {64, 64, 64});
  int N = -1;
  absl::StatusOr<ScalarField> g = ToVertexGrid(v, Padding::kClamp, &N);
  ASSERT_TRUE(g.ok()) << g.status();
  EXPECT_EQ(N, 6);
  EXPECT_EQ(ShapeToString(*g), "65x65x65");
  EXPECT_TRUE(CheckVertexGrid(*g, 6).ok());
  // No resampling: sample (i, j, k) stays at (i, j, k).
  for (uint32_t z = 0; z < 64; z += 7) {
    for (uint32_t y = 0; y < 64; y += 5) {
      for (uint32_t x = 0; x < 64; x += 3) {
        ASSERT_EQ(g->at(Point{x, y, z}), v.at(Point{x, y, z}));
      }
    }
  }
  // Clamp: the last plane repeated.
  EXPECT_EQ(g->at(Point{64, 10, 20}), v.at(Point{63, 10, 20}));
  EXPECT_EQ(g->at(Point{64, 64, 64}), v.at(Point{63, 63, 63}));
  EXPECT_EQ(g->at(Point{5, 64, 7}), v.at(Point{5, 63, 7}));
}

TEST(GridSampling, Head256x256x128GoesToLevel8) {
  ScalarField v = Field(3, {256, 256, 128});
  int N = -1;
  absl::StatusOr<ScalarField> g = ToVertexGrid(v, Padding::kZero, &N);
  ASSERT_TRUE(g.ok()) << g.status();
  EXPECT_EQ(N, 8);
  EXPECT_EQ(ShapeToString(*g), "257x257x257");
  EXPECT_EQ(g->at(Point{255, 255, 127}), v.at(Point{255, 255, 127}));
  EXPECT_EQ(g->at(Point{0, 0, 128}), 0.0f);
  EXPECT_EQ(g->at(Point{256, 0, 0}), 0.0f);
  EXPECT_EQ(g->at(Point{3, 4, 5}), v.at(Point{3, 4, 5}));
}

TEST(GridSampling, PaddingModes) {
  // 3x2 -> N = 1, 3x3: row y = 2 is padding.
  ScalarField v = Field(2, {3, 2});
  v.values[4] = -5;  // the minimum, at (1, 1)
  absl::StatusOr<ScalarField> clamp = ToVertexGrid(v, Padding::kClamp);
  absl::StatusOr<ScalarField> zero = ToVertexGrid(v, Padding::kZero);
  absl::StatusOr<ScalarField> min = ToVertexGrid(v, Padding::kMin);
  ASSERT_TRUE(clamp.ok() && zero.ok() && min.ok());
  EXPECT_EQ(clamp->values, (std::vector<float>{1, 2, 3, 4, -5, 6, 4, -5, 6}));
  EXPECT_EQ(zero->values, (std::vector<float>{1, 2, 3, 4, -5, 6, 0, 0, 0}));
  EXPECT_EQ(min->values, (std::vector<float>{1, 2, 3, 4, -5, 6, -5, -5, -5}));
  // 2x3: column x = 2 is padding.
  ScalarField w = Field(2, {2, 3});
  clamp = ToVertexGrid(w, Padding::kClamp);
  min = ToVertexGrid(w, Padding::kMin);
  ASSERT_TRUE(clamp.ok() && min.ok());
  EXPECT_EQ(clamp->values, (std::vector<float>{1, 2, 2, 3, 4, 4, 5, 6, 6}));
  EXPECT_EQ(min->values, (std::vector<float>{1, 2, 1, 3, 4, 1, 5, 6, 1}));
}

TEST(GridSampling, ExplicitLevelAnd4D) {
  ScalarField v = Field(4, {2, 3, 1, 2});
  absl::StatusOr<ScalarField> g = ToVertexGridAtLevel(v, 2, Padding::kClamp);
  ASSERT_TRUE(g.ok()) << g.status();
  EXPECT_EQ(ShapeToString(*g), "5x5x5x5");
  EXPECT_EQ(g->at(Point{1, 2, 0, 1}), v.at(Point{1, 2, 0, 1}));
  EXPECT_EQ(g->at(Point{4, 4, 4, 4}), v.at(Point{1, 2, 0, 1}));
  EXPECT_EQ(g->at(Point{0, 1, 3, 0}), v.at(Point{0, 1, 0, 0}));
  absl::StatusOr<ScalarField> small = ToVertexGridAtLevel(v, 0, Padding::kClamp);
  ASSERT_FALSE(small.ok());
  EXPECT_EQ(small.status().message(),
            "a 2x3x1x2 volume does not fit the vertex grid of level 0: axis 2 has 3 "
            "samples, the grid 2");
  ASSERT_FALSE(ToVertexGridAtLevel(v, 15, Padding::kClamp).ok());
}

TEST(GridSampling, Checks) {
  EXPECT_TRUE(CheckVertexGridLevel(3, 8).ok());
  EXPECT_TRUE(CheckVertexGridLevel(3, 9).ok());    // 513^3 samples
  EXPECT_FALSE(CheckVertexGridLevel(3, 10).ok());  // 1025^3 > the sample cap
  EXPECT_TRUE(CheckVertexGridLevel(2, 12).ok());
  EXPECT_EQ(CheckVertexGridLevel(6, 9).message(),
            "grid level 9 is not in [0, 8] for dimension 6");
  ScalarField v = Field(3, {5, 5, 4});
  EXPECT_EQ(CheckVertexGrid(v, 2).message(),
            "a 5x5x4 field is not a vertex grid of level 2 (5 samples per axis)");
  v.values.pop_back();
  EXPECT_EQ(ValidateScalarField(v).message(), "a 5x5x4 field has 99 values, expected 100");
  EXPECT_EQ(ParsePadding("min"), Padding::kMin);
  EXPECT_FALSE(ParsePadding("mirror"));
}

}  // namespace
}  // namespace diamesh
