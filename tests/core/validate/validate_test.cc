// Tests for core/validate/validate.h: the validators accept good triangulations and
// reject broken ones, each for the right reason.
#include "core/validate/validate.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/bisection/triangulate.h"
#include "core/cubes/balance.h"
#include "core/cubes/cube_mesh_generators.h"

namespace diamesh {
namespace {

// A 2D mesh on the grid of level `grid` from explicit points and triangles.
SimplexMesh Mesh2D(int grid, const std::vector<std::array<uint32_t, 2>>& pts,
                   const std::vector<std::array<uint32_t, 3>>& tris) {
  SimplexMesh m;
  m.dim = 2;
  m.grid = grid;
  for (const auto& p : pts) m.coords.insert(m.coords.end(), p.begin(), p.end());
  for (const auto& t : tris) m.simplices.insert(m.simplices.end(), t.begin(), t.end());
  return m;
}

// The square [0,2]^2 (grid 1) as two triangles.
SimplexMesh TwoTriangles() {
  return Mesh2D(1, {{0, 0}, {2, 0}, {0, 2}, {2, 2}}, {{0, 1, 2}, {1, 3, 2}});
}

bool Contains(const absl::Status& st, const std::string& s) {
  return std::string(st.message()).find(s) != std::string::npos;
}

SimplexMesh Triangulated(int d, GeneratorKind kind, int level, uint64_t seed = 1) {
  absl::StatusOr<CubeMesh> m = GenerateCubeMesh(d, kind, level, seed);
  EXPECT_TRUE(m.ok());
  absl::StatusOr<SimplexMesh> t = Triangulate(Balance(*m, Connectivity::kEdge));
  EXPECT_TRUE(t.ok()) << t.status();
  return *t;
}

void RemoveSimplex(SimplexMesh& m, size_t t) {
  const int n = m.dim + 1;
  m.simplices.erase(m.simplices.begin() + t * n, m.simplices.begin() + (t + 1) * n);
  if (!m.level.empty()) m.level.erase(m.level.begin() + t);
  if (!m.diamond_class.empty()) m.diamond_class.erase(m.diamond_class.begin() + t);
}

void DuplicateSimplex(SimplexMesh& m, size_t t) {
  const int n = m.dim + 1;
  std::vector<uint32_t> copy(m.simplices.begin() + t * n, m.simplices.begin() + (t + 1) * n);
  m.simplices.insert(m.simplices.end(), copy.begin(), copy.end());
  if (!m.level.empty()) m.level.push_back(m.level[t]);
  if (!m.diamond_class.empty()) m.diamond_class.push_back(m.diamond_class[t]);
}

TEST(CheckConforming, AcceptsGoodMeshes) {
  EXPECT_TRUE(CheckConforming(TwoTriangles()).ok());
  EXPECT_TRUE(CheckVolume(TwoTriangles()).ok());
  EXPECT_TRUE(CheckTriangulation(TwoTriangles(), 1).ok());
}

TEST(CheckConforming, RemovedSimplexFails) {
  for (int d = 2; d <= 4; ++d) {
    const SimplexMesh good = Triangulated(d, GeneratorKind::kPoint, d == 2 ? 5 : 3);
    ASSERT_TRUE(CheckConforming(good).ok());
    ASSERT_TRUE(CheckVolume(good).ok());
    // Remove several different simplices, one at a time: at the start, the
    // middle, the end.
    for (size_t t : {size_t{0}, good.num_simplices() / 2, good.num_simplices() - 1}) {
      SimplexMesh bad = good;
      RemoveSimplex(bad, t);
      const absl::Status c = CheckConforming(bad);
      EXPECT_FALSE(c.ok()) << "d=" << d << " removed " << t;
      EXPECT_EQ(c.code(), absl::StatusCode::kFailedPrecondition);
      EXPECT_FALSE(CheckVolume(bad).ok()) << "d=" << d << " removed " << t;
      EXPECT_FALSE(CheckTriangulation(bad, 0).ok());
    }
  }
  // A square missing one of its two triangles: the diagonal is an interior
  // facet with one simplex.
  SimplexMesh half = TwoTriangles();
  RemoveSimplex(half, 1);
  EXPECT_TRUE(Contains(CheckConforming(half), "crack or a hanging vertex"))
      << CheckConforming(half);
  EXPECT_TRUE(Contains(CheckVolume(half), "0.5")) << CheckVolume(half);
}

TEST(CheckConforming, DuplicatedSimplexFails) {
  for (int d = 2; d <= 4; ++d) {
    const SimplexMesh good = Triangulated(d, GeneratorKind::kRandom, d == 2 ? 4 : 2, 3);
    for (size_t t : {size_t{0}, good.num_simplices() / 3, good.num_simplices() - 1}) {
      SimplexMesh bad = good;
      DuplicateSimplex(bad, t);
      const absl::Status c = CheckConforming(bad);
      EXPECT_FALSE(c.ok()) << "d=" << d << " duplicated " << t;
      // Either an interior facet shared by three or a boundary facet by two.
      EXPECT_TRUE(Contains(c, "shared by")) << c;
      EXPECT_FALSE(CheckVolume(bad).ok());
    }
  }
  SimplexMesh twice = TwoTriangles();
  DuplicateSimplex(twice, 0);
  EXPECT_FALSE(CheckConforming(twice).ok());
}

TEST(CheckConforming, HangingVertexFails) {
  // [0,2]^2 on grid 1: the lower-left triangle (0,0) (2,0) (0,2) whole,
  // the upper-right one split at the diagonal's midpoint (1,1). The volume
  // is right; the diagonal has a T-junction.
  const SimplexMesh t = Mesh2D(1, {{0, 0}, {2, 0}, {0, 2}, {2, 2}, {1, 1}},
                               {{0, 1, 2}, {1, 3, 4}, {3, 2, 4}});
  EXPECT_TRUE(CheckVolume(t).ok()) << CheckVolume(t);
  const absl::Status c = CheckConforming(t);
  EXPECT_FALSE(c.ok());
  EXPECT_TRUE(Contains(c, "crack or a hanging vertex")) << c;
  // Splitting the other triangle at (1,1) too makes it conforming.
  const SimplexMesh fixed = Mesh2D(1, {{0, 0}, {2, 0}, {0, 2}, {2, 2}, {1, 1}},
                                   {{0, 1, 4}, {2, 0, 4}, {1, 3, 4}, {3, 2, 4}});
  EXPECT_TRUE(CheckConforming(fixed).ok()) << CheckConforming(fixed);
  EXPECT_TRUE(CheckVolume(fixed).ok());
}

TEST(CheckConforming, BoundaryFacetSharedTwiceFails) {
  // Two triangles on the same side of the bottom edge, overlapping: the
  // bottom edge is a boundary facet of both.
  const SimplexMesh t = Mesh2D(1, {{0, 0}, {2, 0}, {0, 2}, {2, 2}}, {{0, 1, 2}, {0, 1, 3}});
  const absl::Status c = CheckConforming(t);
  EXPECT_FALSE(c.ok());
  EXPECT_TRUE(Contains(c, "boundary facet")) << c;
}

TEST(CheckConforming, DegenerateSimplexFails) {
  // (0,0) (1,1) (2,2) is collinear.
  SimplexMesh t = Mesh2D(1, {{0, 0}, {2, 0}, {0, 2}, {2, 2}, {1, 1}},
                         {{0, 1, 2}, {1, 3, 2}, {0, 4, 3}});
  const absl::Status c = CheckConforming(t);
  EXPECT_FALSE(c.ok());
  EXPECT_TRUE(Contains(c, "degenerate")) << c;
  EXPECT_EQ(ScaledVolume(t, 2), 0u);
  // A simplex with a repeated vertex.
  SimplexMesh r = TwoTriangles();
  r.simplices[1] = r.simplices[0];
  EXPECT_TRUE(Contains(CheckConforming(r), "degenerate")) << CheckConforming(r);
  // 3D: four coplanar points.
  SimplexMesh f;
  f.dim = 3;
  f.grid = 1;
  f.coords = {0, 0, 0, 2, 0, 0, 0, 2, 0, 2, 2, 0};
  f.simplices = {0, 1, 2, 3};
  EXPECT_TRUE(Contains(CheckConforming(f), "degenerate")) << CheckConforming(f);
}

TEST(CheckConforming, OutOfRangeVertexIndexFails) {
  SimplexMesh t = TwoTriangles();
  t.simplices[4] = 4;  // there are 4 vertices: 0..3
  const absl::Status c = CheckConforming(t);
  EXPECT_FALSE(c.ok());
  EXPECT_TRUE(Contains(c, "vertex index 4")) << c;
  t.simplices[4] = 0xffffffffu;
  EXPECT_FALSE(CheckConforming(t).ok());
  // A truncated simplex array.
  SimplexMesh s = TwoTriangles();
  s.simplices.pop_back();
  EXPECT_FALSE(CheckConforming(s).ok());
}

TEST(CheckVolume, ExactArithmetic) {
  // ScaledVolume is |det| = d! vol on the integer grid.
  const SimplexMesh t = TwoTriangles();
  EXPECT_EQ(ScaledVolume(t, 0), 4u);
  EXPECT_EQ(ScaledVolume(t, 1), 4u);
  EXPECT_TRUE(CheckOrientation(t).ok()) << CheckOrientation(t);
  EXPECT_TRUE(CheckVolume(t).ok()) << CheckVolume(t);
  // An inverted simplex keeps |det| but subtracts from the signed sum, as a
  // viewer's integration sees it, and fails the orientation check.
  SimplexMesh flipped = t;
  std::swap(flipped.simplices[0], flipped.simplices[1]);
  EXPECT_EQ(ScaledVolume(flipped, 0), 4u);
  EXPECT_EQ(SignedScaledVolume(flipped, 0), -4);
  EXPECT_TRUE(Contains(CheckVolume(flipped), "0 of the domain")) << CheckVolume(flipped);
  const absl::Status o = CheckOrientation(flipped);
  EXPECT_TRUE(Contains(o, "1 of 2 simplices are negatively oriented")) << o;
  EXPECT_TRUE(Contains(o, "simplex 0")) << o;
  EXPECT_FALSE(CheckTriangulation(flipped, 0).ok());
  // A matrix that needs a row swap (zero pivot): (0,0,0), (0,1,0) -> the
  // first edge has a zero x component.
  SimplexMesh p;
  p.dim = 3;
  p.grid = 2;
  p.coords = {0, 0, 0, 0, 1, 0, 3, 0, 0, 1, 1, 2};
  p.simplices = {0, 1, 2, 3};
  EXPECT_EQ(ScaledVolume(p, 0), 6u);  // |det [[0,1,0],[3,0,0],[1,1,2]]|
  // 6D on the finest grid: the Kuhn simplex of the whole domain has
  // d! vol = 2^(6*9) exactly.
  SimplexMesh big;
  big.dim = 6;
  big.grid = MaxGridLevel(6);
  const uint32_t n = 1u << big.grid;
  for (int v = 0; v <= 6; ++v) {
    for (int k = 0; k < 6; ++k) big.coords.push_back(k < v ? n : 0);
    big.simplices.push_back(v);
  }
  EXPECT_TRUE(ScaledVolume(big, 0) == static_cast<unsigned __int128>(1) << (6 * big.grid));
  // A 1-unit (in grid terms) perturbation changes the volume: exact.
  SimplexMesh off = big;
  off.coords[6 * 6 + 5] -= 1;  // vertex 6, axis 5: a diagonal entry
  EXPECT_FALSE(ScaledVolume(off, 0) == ScaledVolume(big, 0));
}

TEST(CheckTheorem51, Bounds) {
  // Two triangles: fine for 1 cube (2 <= 2 <= 8), not for 2 cubes (4).
  const SimplexMesh t = TwoTriangles();
  EXPECT_TRUE(CheckTheorem51(t, 1).ok());
  const absl::Status lo = CheckTheorem51(t, 2);
  EXPECT_FALSE(lo.ok());
  EXPECT_TRUE(Contains(lo, "outside Theorem 5.1")) << lo;
  // Nine triangles for one cube: above 2^2 2! = 8. Eight is allowed.
  SimplexMesh many = t;
  for (int i = 0; i < 6; ++i) DuplicateSimplex(many, 0);
  ASSERT_EQ(many.num_simplices(), 8u);
  EXPECT_TRUE(CheckTheorem51(many, 1).ok());
  DuplicateSimplex(many, 0);
  EXPECT_FALSE(CheckTheorem51(many, 1).ok());
  // Real triangulations are within the bounds, and the bounds are exact
  // for uniform meshes.
  for (int d = 2; d <= 4; ++d) {
    absl::StatusOr<CubeMesh> u = GenerateCubeMesh(d, GeneratorKind::kUniform, 2);
    absl::StatusOr<SimplexMesh> tu = Triangulate(*u);
    ASSERT_TRUE(tu.ok());
    EXPECT_TRUE(CheckTheorem51(*tu, u->cubes.size()).ok());
    EXPECT_FALSE(CheckTheorem51(*tu, u->cubes.size() + 1).ok());
  }
}

TEST(CountShapeClasses, Similarity) {
  // Two isosceles right triangles of different size (and orientation):
  // one class.
  const SimplexMesh similar =
      Mesh2D(3, {{0, 0}, {2, 0}, {0, 2}, {4, 4}, {8, 4}, {8, 8}}, {{0, 1, 2}, {3, 4, 5}});
  EXPECT_EQ(CountShapeClasses(similar), 1);
  // An isosceles right triangle and a 1x2 right triangle: two classes.
  const SimplexMesh different =
      Mesh2D(3, {{0, 0}, {2, 0}, {0, 2}, {4, 4}, {8, 4}, {8, 6}}, {{0, 1, 2}, {3, 4, 5}});
  EXPECT_EQ(CountShapeClasses(different), 2);
  // Reflected and scaled 1x2 triangles stay one class.
  const SimplexMesh mirrored =
      Mesh2D(3, {{0, 0}, {2, 0}, {0, 1}, {8, 8}, {4, 8}, {8, 6}}, {{0, 1, 2}, {3, 4, 5}});
  EXPECT_EQ(CountShapeClasses(mirrored), 1);
  // The vertex order inside a simplex does not matter.
  SimplexMesh permuted = similar;
  std::swap(permuted.simplices[3], permuted.simplices[5]);
  EXPECT_EQ(CountShapeClasses(permuted), 1);
}

TEST(CountShapeClasses, PointSimplexDoesNotDivideByZero) {
  // A simplex whose vertices coincide has all squared lengths 0 (gcd 0).
  // It is its own class; counting must not divide by zero.
  SimplexMesh t = TwoTriangles();
  t.simplices.insert(t.simplices.end(), {3, 3, 3});
  EXPECT_EQ(CountShapeClasses(t), 2);
  EXPECT_FALSE(CheckConforming(t).ok());
  EXPECT_FALSE(CheckTriangulation(t, 1).ok());
}

TEST(CheckTriangulation, TooManyShapeClassesFails) {
  // [0,4]^2 fanned from the off-centre point (1,2): conforming, exact
  // volume, but 3 similarity classes > d = 2.
  const SimplexMesh t = Mesh2D(2, {{0, 0}, {4, 0}, {4, 4}, {0, 4}, {1, 2}},
                               {{0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}});
  ASSERT_TRUE(CheckConforming(t).ok()) << CheckConforming(t);
  ASSERT_TRUE(CheckVolume(t).ok()) << CheckVolume(t);
  EXPECT_EQ(CountShapeClasses(t), 3);
  const absl::Status st = CheckTriangulation(t, 0);
  EXPECT_FALSE(st.ok());
  EXPECT_TRUE(Contains(st, "similarity classes")) << st;
}

TEST(MaxValence, Counts) {
  const SimplexMesh fan = Mesh2D(1, {{0, 0}, {2, 0}, {0, 2}, {2, 2}, {1, 1}},
                                 {{0, 1, 4}, {2, 0, 4}, {1, 3, 4}, {3, 2, 4}});
  EXPECT_EQ(MaxValence(fan), 4);
  EXPECT_EQ(MaxValence(TwoTriangles()), 2);
}

TEST(CountDiamonds, FromSpines) {
  // The two Kuhn triangles of a square are one 0-diamond: the same spine
  // (vertex 0, vertex 2) = (0,0)-(2,2).
  SimplexMesh t = Mesh2D(1, {{0, 0}, {2, 0}, {2, 2}, {0, 2}}, {{0, 1, 2}, {0, 3, 2}});
  t.diamond_class = {0, 0};
  EXPECT_EQ(CountDiamonds(t), 1);
  // Claiming class 1 makes the spines (0,0)-(2,0) and (0,0)-(0,2): two.
  t.diamond_class = {1, 1};
  EXPECT_EQ(CountDiamonds(t), 2);
}

TEST(ClosedFormSimplexCount, UniformAndVariant) {
  for (int d = 2; d <= 5; ++d) {
    absl::StatusOr<CubeMesh> u = GenerateCubeMesh(d, GeneratorKind::kUniform, d <= 3 ? 3 : 1);
    ASSERT_TRUE(u.ok());
    const int64_t n = static_cast<int64_t>(u->cubes.size());
    EXPECT_EQ(ClosedFormSimplexCount(*u), n * Factorial(d));
    EXPECT_EQ(ClosedFormSimplexCount(*u, true), 2 * n * Factorial(d));
  }
}

}  // namespace
}  // namespace diamesh
