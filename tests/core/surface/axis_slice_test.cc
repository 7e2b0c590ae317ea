#include "core/surface/axis_slice.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "core/bisection/triangulate.h"
#include "core/cubes/balance.h"
#include "core/cubes/cube_mesh_generators.h"

namespace diamesh {
namespace {

using ::testing::HasSubstr;

SimplexMesh Mesh(int d, GeneratorKind kind, int level, uint64_t seed) {
  absl::StatusOr<CubeMesh> m = GenerateCubeMesh(d, kind, level, seed);
  EXPECT_TRUE(m.ok()) << m.status();
  absl::StatusOr<SimplexMesh> t = Triangulate(Balance(*m, Connectivity::kEdge));
  EXPECT_TRUE(t.ok()) << t.status();
  return *t;
}

// det(p_1 - p_0, ..., p_n - p_0) by elimination in long double.
long double Det(const PointMesh& m, size_t t) {
  const int n = m.dim;
  long double a[6][6];
  const uint32_t* c = &m.cells[t * (n + 1)];
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < n; ++k) {
      a[i][k] = static_cast<long double>(m.points[c[i + 1] * n + k]) - m.points[c[0] * n + k];
    }
  }
  long double det = 1;
  for (int col = 0; col < n; ++col) {
    int pivot = col;
    for (int r = col + 1; r < n; ++r) {
      if (std::fabs(a[r][col]) > std::fabs(a[pivot][col])) pivot = r;
    }
    if (a[pivot][col] == 0) return 0;
    if (pivot != col) {
      std::swap(a[pivot], a[col]);
      det = -det;
    }
    det *= a[col][col];
    for (int r = col + 1; r < n; ++r) {
      const long double f = a[r][col] / a[col][col];
      for (int k = col; k < n; ++k) a[r][k] -= f * a[col][k];
    }
  }
  return det;
}

// The properties of a slice of the unit cube's mesh: every cell positively
// oriented; every facet in one cell (on the cube's boundary) or two; no
// cell twice; the cells' volumes sum to the cross-section's, 1.
void ExpectGoodSlice(const PointMesh& s, int dim, const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_EQ(s.dim, dim);
  ASSERT_GT(s.num_cells(), 0u);
  long double volume = 0, factorial = 1;
  for (int k = 2; k <= dim; ++k) factorial *= k;
  std::map<std::vector<uint32_t>, int> facets;
  std::set<std::vector<uint32_t>> seen;
  for (size_t t = 0; t < s.num_cells(); ++t) {
    const long double det = Det(s, t);
    ASSERT_GT(det, 0) << "cell " << t;
    volume += det / factorial;
    std::vector<uint32_t> cell(&s.cells[t * (dim + 1)], &s.cells[(t + 1) * (dim + 1)]);
    std::sort(cell.begin(), cell.end());
    ASSERT_TRUE(seen.insert(cell).second) << "cell " << t << " twice";
    for (int skip = 0; skip <= dim; ++skip) {
      std::vector<uint32_t> f = cell;
      f.erase(f.begin() + skip);
      ++facets[f];
    }
  }
  EXPECT_NEAR(static_cast<double>(volume), 1.0, 1e-9);
  for (const auto& [f, n] : facets) {
    ASSERT_LE(n, 2);
    if (n == 2) continue;
    bool on_boundary = false;
    for (int k = 0; k < dim && !on_boundary; ++k) {
      for (double side : {0.0, 1.0}) {
        bool all = true;
        for (uint32_t p : f) all = all && s.points[p * dim + k] == side;
        on_boundary = on_boundary || all;
      }
    }
    ASSERT_TRUE(on_boundary) << "a facet in one cell inside the cube";
  }
}

AxisCut Cut(int axis, int64_t n, int64_t m) { return AxisCut{axis, n, m}; }

// A linear field in 4D, and its values at a 4D mesh's vertices.
double Linear(double x, double y, double z, double t) { return 0.5 * x - y + 0.25 * z + 2 * t; }
std::vector<float> LinearValues(const SimplexMesh& mesh) {
  std::vector<float> values(mesh.num_vertices());
  const double scale = std::ldexp(1.0, -mesh.grid);
  for (size_t v = 0; v < values.size(); ++v) {
    const uint32_t* c = &mesh.coords[v * 4];
    values[v] = static_cast<float>(Linear(c[0] * scale, c[1] * scale, c[2] * scale, c[3] * scale));
  }
  return values;
}

// Every axis, at values between vertex planes, on them (0.5, 0.25 are on
// the grid), and at both ends, for random, sphere and point meshes of 3D to
// 5D: conforming, positive, volume 1.
TEST(SliceMesh, ConformingPositiveAndExactVolume) {
  for (int d = 3; d <= 5; ++d) {
    for (GeneratorKind kind : {GeneratorKind::kRandom, GeneratorKind::kSphere,
                               GeneratorKind::kPoint}) {
      if (d == 5 && kind != GeneratorKind::kPoint) continue;  // seconds each
      const SimplexMesh mesh = Mesh(d, kind, d == 3 ? 4 : d == 4 ? 3 : 2, 7);
      for (int axis = 0; axis < d; ++axis) {
        for (auto [n, m] : {std::pair{0, 1}, std::pair{1, 1}, std::pair{1, 2}, std::pair{1, 4},
                            std::pair{37, 100}, std::pair{123456789, 1000000000}}) {
          absl::StatusOr<PointMesh> s = SliceMesh(mesh, {Cut(axis, n, m)});
          ASSERT_TRUE(s.ok()) << s.status();
          ExpectGoodSlice(*s, d - 1,
                          "d=" + std::to_string(d) + " kind=" + std::to_string(int(kind)) +
                              " axis=" + std::to_string(axis) + " at " + std::to_string(n) +
                              "/" + std::to_string(m));
          EXPECT_EQ(s->level.size(), s->num_cells());
        }
      }
    }
  }
}

// Two cuts: 4D to 2D and 5D to 3D, in either order of the axes.
TEST(SliceMesh, SeveralCuts) {
  const SimplexMesh m4 = Mesh(4, GeneratorKind::kRandom, 3, 3);
  for (auto cuts : {std::vector{Cut(3, 3, 10), Cut(0, 1, 2)}, std::vector{Cut(0, 1, 2), Cut(3, 3, 10)},
                    std::vector{Cut(1, 0, 1), Cut(2, 1, 1)}}) {
    absl::StatusOr<PointMesh> s = SliceMesh(m4, cuts);
    ASSERT_TRUE(s.ok()) << s.status();
    ExpectGoodSlice(*s, 2, "4D to 2D");
  }
  const SimplexMesh m5 = Mesh(5, GeneratorKind::kPoint, 3, 1);
  absl::StatusOr<PointMesh> s = SliceMesh(m5, {Cut(4, 7, 10), Cut(3, 1, 3)});
  ASSERT_TRUE(s.ok()) << s.status();
  ExpectGoodSlice(*s, 3, "5D to 3D");
}

// A slice at a value met by no vertex is generic: cutting a 3D mesh at a
// vertex plane (z = 1/2) instead gives the triangles of the mesh's faces
// there, each exactly once.
TEST(SliceMesh, OnAVertexPlaneTheFacesThemselves) {
  const SimplexMesh mesh = Mesh(3, GeneratorKind::kSphere, 4, 1);
  absl::StatusOr<PointMesh> s = SliceMesh(mesh, {Cut(2, 1, 2)});
  ASSERT_TRUE(s.ok()) << s.status();
  // Every slice point is a mesh vertex on the plane.
  const uint32_t half = uint32_t{1} << (mesh.grid - 1);
  size_t on_plane = 0;
  for (size_t v = 0; v < mesh.num_vertices(); ++v) on_plane += mesh.coords[v * 3 + 2] == half;
  EXPECT_EQ(s->num_points(), on_plane);
  ExpectGoodSlice(*s, 2, "z = 1/2");
}

// Values are interpolated along the cut edges: a linear field is exact.
TEST(SliceMesh, ValuesOfALinearFieldAreExact) {
  const SimplexMesh mesh = Mesh(4, GeneratorKind::kSphere, 3, 1);
  const std::vector<float> values = LinearValues(mesh);
  absl::StatusOr<PointMesh> s = SliceMesh(mesh, {Cut(3, 3, 10)}, values);
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(s->values.size(), s->num_points());
  for (size_t p = 0; p < s->num_points(); ++p) {
    const double* x = &s->points[p * 3];
    EXPECT_NEAR(s->values[p], Linear(x[0], x[1], x[2], 0.3), 1e-5) << p;
  }
}

// Two cuts: values are still exact for a linear field (each crossing point
// has its own denominator after the first cut).
TEST(SliceMesh, ValuesOfALinearFieldAreExactAfterTwoCuts) {
  const SimplexMesh mesh = Mesh(4, GeneratorKind::kRandom, 3, 5);
  const std::vector<float> values = LinearValues(mesh);
  absl::StatusOr<PointMesh> s = SliceMesh(mesh, {Cut(3, 3, 10), Cut(0, 37, 100)}, values);
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(s->values.size(), s->num_points());
  for (size_t p = 0; p < s->num_points(); ++p) {
    const double* x = &s->points[p * 2];
    EXPECT_NEAR(s->values[p], Linear(0.37, x[0], x[1], 0.3), 1e-5) << p;
  }
}

// A mesh whose top is only local there (an L-shaped region, as a box
// extraction leaves): the faces in the plane with no cell above them are
// still cut, once.
TEST(SliceMesh, FacesOnALocalTopBoundary) {
  const SimplexMesh full = Mesh(3, GeneratorKind::kSphere, 4, 1);
  SimplexMesh l = full;
  l.simplices.clear();
  l.level.clear();
  l.diamond_class.clear();
  const uint32_t half = uint32_t{1} << (full.grid - 1);
  for (size_t t = 0; t < full.num_simplices(); ++t) {
    uint64_t x = 0, z = 0;
    for (int v = 0; v < 4; ++v) {
      x += full.coords[full.simplex(t)[v] * 3 + 0];
      z += full.coords[full.simplex(t)[v] * 3 + 2];
    }
    if (x > 4 * half && z > 4 * half) continue;  // the corner block x, z > 1/2
    l.simplices.insert(l.simplices.end(), full.simplex(t), full.simplex(t) + 4);
    l.level.push_back(full.level[t]);
    l.diamond_class.push_back(full.diamond_class[t]);
  }
  ASSERT_LT(l.num_simplices(), full.num_simplices());
  // At z = 1/2 the region's section is the whole square: the half with
  // x > 1/2 lies on the top of the block below it.
  absl::StatusOr<PointMesh> s = SliceMesh(l, {Cut(2, 1, 2)});
  ASSERT_TRUE(s.ok()) << s.status();
  ExpectGoodSlice(*s, 2, "L-shaped region at z = 1/2");
}

TEST(ParseAxisCut, GoodAndBad) {
  absl::StatusOr<AxisCut> c = ParseAxisCut("t=0.375", 4);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->axis, 3);
  EXPECT_EQ(c->numerator, 3);
  EXPECT_EQ(c->denominator, 8);
  c = ParseAxisCut("2=1", 3);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->axis, 1);
  EXPECT_EQ(c->numerator, 1);
  EXPECT_EQ(c->denominator, 1);
  EXPECT_TRUE(ParseAxisCut("x=.5", 2).ok());
  for (auto [text, says] : {std::pair{"t0.5", "expected AXIS=VALUE"},
                            std::pair{"w=0.5", "axis 'w' is not 1..4"},
                            std::pair{"5=0.5", "axis 5 is outside 1..4"},
                            std::pair{"t=1.5", "outside [0, 1]"},
                            std::pair{"t=-0.5", "is not a decimal number"},
                            std::pair{"t=0.1234567891", "more than 9 digits"},
                            std::pair{"t=", "is not a decimal number"}}) {
    absl::StatusOr<AxisCut> bad = ParseAxisCut(text, 4);
    ASSERT_FALSE(bad.ok()) << text;
    EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(bad.status().message()), HasSubstr(says)) << text;
  }
}

TEST(SliceMesh, RefusesBadCuts) {
  const SimplexMesh mesh = Mesh(3, GeneratorKind::kUniform, 1, 1);
  EXPECT_THAT(std::string(SliceMesh(mesh, {Cut(0, 1, 2), Cut(0, 1, 3)}).status().message()),
              HasSubstr("cut twice"));
  EXPECT_THAT(std::string(SliceMesh(mesh, {Cut(0, 1, 2), Cut(1, 1, 2), Cut(2, 1, 2)})
                              .status()
                              .message()),
              HasSubstr("takes 1 to 2 slices"));
  EXPECT_FALSE(SliceMesh(mesh, {Cut(3, 1, 2)}).ok());
  EXPECT_FALSE(SliceMesh(mesh, {Cut(0, 3, 2)}).ok());
}

}  // namespace
}  // namespace diamesh
