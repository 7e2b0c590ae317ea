#include "core/baseline/plantinga_vegter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <random>
#include <set>
#include <vector>

#include "core/bisection/triangulate.h"
#include "core/cubes/balance.h"
#include "core/cubes/cube_mesh_generators.h"
#include "core/cubes/vertex_cache.h"
#include "core/validate/validate.h"

namespace diamesh {
namespace {

CubeMesh Balanced(GeneratorKind kind, int level, uint64_t seed = 1, int d = 3) {
  absl::StatusOr<CubeMesh> m = GenerateCubeMesh(d, kind, level, seed);
  EXPECT_TRUE(m.ok()) << m.status();
  return Balance(*m, Connectivity::kEdge);
}

__int128 SignedVolume(const SimplexMesh& t, size_t s) {
  const uint32_t* v = t.simplex(s);
  __int128 m[3][3];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      m[r][c] = __int128{t.coords[size_t{v[r + 1]} * 3 + c]} - __int128{t.coords[size_t{v[0]} * 3 + c]};
    }
  }
  return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
         m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
         m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}

// 12 + 2 per refined edge + 2 per split face, from the cubes alone.
int64_t ExpectedCount(const CubeMesh& cubes) {
  const int grid = MaxLevelOf(cubes) + 1;
  const VertexCache cache = VertexCache::Build(cubes, grid);
  int64_t total = 0;
  for (const Cube& c : cubes.cubes) {
    const Point lo = CubeCorner(3, grid, c, 0);
    const uint32_t s = uint32_t{1} << (grid - c.level);
    int64_t n = 12;
    // Points of the 3x3x3 lattice of the cube with one coordinate at the
    // middle are edge midpoints; two at the middle, face centres.
    for (int i = 0; i < 27; ++i) {
      const int o[3] = {i % 3, (i / 3) % 3, i / 9};
      const int mids = (o[0] == 1) + (o[1] == 1) + (o[2] == 1);
      if (mids != 1 && mids != 2) continue;
      Point p = lo;
      for (int k = 0; k < 3; ++k) p[k] += o[k] * (s / 2);
      if (cache.Contains(PackPoint(3, p))) n += 2;
    }
    total += n;
  }
  return total;
}

void ExpectValid(const CubeMesh& cubes) {
  absl::StatusOr<SimplexMesh> t = TriangulatePlantingaVegter(cubes);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_TRUE(CheckConforming(*t).ok()) << CheckConforming(*t);
  EXPECT_TRUE(CheckVolume(*t).ok()) << CheckVolume(*t);
  EXPECT_EQ(static_cast<int64_t>(t->num_simplices()), ExpectedCount(cubes));
  EXPECT_EQ(t->num_vertices(), VertexCache::Build(cubes, t->grid).size() + cubes.cubes.size());
  ASSERT_EQ(t->level.size(), t->num_simplices());
  EXPECT_TRUE(t->diamond_class.empty());
  for (size_t s = 0; s < t->num_simplices(); ++s) {
    ASSERT_GT(SignedVolume(*t, s), 0) << "tetrahedron " << s << " is not positive";
  }
  EXPECT_GE(t->num_simplices(), 12 * cubes.cubes.size());
}

TEST(SquareDelaunay, EveryMidpointSubset) {
  for (unsigned mask = 0; mask < 16; ++mask) {
    const auto& tris = SquareDelaunay(mask);
    const int n = 4 + std::popcount(mask);
    ASSERT_EQ(static_cast<int>(tris.size()), n - 2) << "mask " << mask;
    std::set<int> used;
    int64_t twice_area = 0;
    for (const auto& t : tris) {
      const auto& a = kSquareBoundary[t[0]];
      const auto& b = kSquareBoundary[t[1]];
      const auto& c = kSquareBoundary[t[2]];
      const int64_t o = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
      EXPECT_GT(o, 0) << "mask " << mask << ": not counter-clockwise or degenerate";
      twice_area += o;
      for (int v : t) {
        used.insert(v);
        EXPECT_TRUE(v % 2 == 0 || ((mask >> (v / 2)) & 1u)) << "absent point used";
      }
      // Delaunay: no point of the set strictly inside the circumcircle.
      for (int p = 0; p < 8; ++p) {
        if (p % 2 == 1 && !((mask >> (p / 2)) & 1u)) continue;
        const auto& d = kSquareBoundary[p];
        auto row = [&](const std::array<int, 2>& q) {
          const int64_t x = q[0] - d[0], y = q[1] - d[1];
          return std::array<int64_t, 3>{x, y, x * x + y * y};
        };
        const auto r0 = row(a), r1 = row(b), r2 = row(c);
        const int64_t det = r0[0] * (r1[1] * r2[2] - r1[2] * r2[1]) -
                            r0[1] * (r1[0] * r2[2] - r1[2] * r2[0]) +
                            r0[2] * (r1[0] * r2[1] - r1[1] * r2[0]);
        EXPECT_LE(det, 0) << "mask " << mask << ": point " << p << " inside a circumcircle";
      }
    }
    EXPECT_EQ(twice_area, 8) << "mask " << mask;  // the [0,2]^2 square
    EXPECT_EQ(static_cast<int>(used.size()), n) << "mask " << mask;
  }
  // The tie-break on a plain square: the diagonal from (0,0) to (2,2).
  const auto& plain = SquareDelaunay(0);
  ASSERT_EQ(plain.size(), 2u);
  EXPECT_EQ(plain[0], (std::array<int, 3>{0, 2, 4}));
  EXPECT_EQ(plain[1], (std::array<int, 3>{4, 6, 0}));
}

TEST(PlantingaVegter, UniformIsTwelvePerCube) {
  const CubeMesh cubes = Balanced(GeneratorKind::kUniform, 3);
  absl::StatusOr<SimplexMesh> t = TriangulatePlantingaVegter(cubes);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_EQ(t->num_simplices(), 12 * cubes.cubes.size());
  ExpectValid(cubes);
}

TEST(PlantingaVegter, RandomOctrees) {
  for (uint64_t seed = 1; seed <= 5; ++seed) ExpectValid(Balanced(GeneratorKind::kRandom, 5, seed));
}

TEST(PlantingaVegter, PointCascade) {
  ExpectValid(Balanced(GeneratorKind::kPoint, 7, 1));
  ExpectValid(Balanced(GeneratorKind::kPoint, 6, 3));
}

TEST(PlantingaVegter, SphereOctrees) {
  ExpectValid(Balanced(GeneratorKind::kSphere, 4));
  ExpectValid(Balanced(GeneratorKind::kSphere, 6));
}

using TriangleKey = std::array<uint64_t, 3>;

// The tetrahedra as sets of packed points (geometric, index-free).
std::multiset<std::array<uint64_t, 4>> GeometricTets(const SimplexMesh& t) {
  std::multiset<std::array<uint64_t, 4>> out;
  for (size_t s = 0; s < t.num_simplices(); ++s) {
    std::array<uint64_t, 4> k{};
    for (int v = 0; v < 4; ++v) k[v] = PackPoint(3, t.vertex(t.simplex(s)[v]));
    std::sort(k.begin(), k.end());
    out.insert(k);
  }
  return out;
}

TEST(PlantingaVegter, DeterministicAndIndependentOfCubeOrder) {
  const CubeMesh cubes = Balanced(GeneratorKind::kRandom, 5, 7);
  absl::StatusOr<SimplexMesh> a = TriangulatePlantingaVegter(cubes);
  absl::StatusOr<SimplexMesh> b = TriangulatePlantingaVegter(cubes);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->coords, b->coords);
  EXPECT_EQ(a->simplices, b->simplices);
  EXPECT_EQ(a->level, b->level);
  CubeMesh shuffled = cubes;
  std::mt19937_64 rng(42);
  std::shuffle(shuffled.cubes.begin(), shuffled.cubes.end(), rng);
  absl::StatusOr<SimplexMesh> c = TriangulatePlantingaVegter(shuffled);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(GeometricTets(*a), GeometricTets(*c));
}

// Both cubes on either side of every face (or sub-face) triangulate it the
// same way: each face triangle (a tetrahedron minus its cube centre) that is
// not on the domain boundary is produced by exactly two different cubes.
TEST(PlantingaVegter, FaceTriangulationsAgree) {
  for (GeneratorKind kind : {GeneratorKind::kSphere, GeneratorKind::kRandom, GeneratorKind::kPoint}) {
    const CubeMesh cubes = Balanced(kind, 5, 3);
    absl::StatusOr<SimplexMesh> t = TriangulatePlantingaVegter(cubes);
    ASSERT_TRUE(t.ok());
    const uint32_t base = static_cast<uint32_t>(t->num_vertices() - cubes.cubes.size());
    const uint32_t top = uint32_t{1} << t->grid;
    std::map<TriangleKey, std::vector<uint32_t>> owners;
    for (size_t s = 0; s < t->num_simplices(); ++s) {
      const uint32_t* v = t->simplex(s);
      ASSERT_GE(v[0], base);  // the cone apex is the cube centre
      TriangleKey k{v[1], v[2], v[3]};
      std::sort(k.begin(), k.end());
      owners[k].push_back(v[0] - base);
    }
    int64_t interior = 0;
    for (const auto& [k, cells] : owners) {
      bool boundary = false;
      for (int axis = 0; axis < 3; ++axis) {
        for (uint32_t wall : {0u, top}) {
          bool all = true;
          for (uint32_t v : k) all = all && t->vertex(v)[axis] == wall;
          boundary = boundary || all;
        }
      }
      if (boundary) {
        EXPECT_EQ(cells.size(), 1u);
      } else {
        ASSERT_EQ(cells.size(), 2u) << "face triangle seen from " << cells.size() << " cubes";
        EXPECT_NE(cells[0], cells[1]);
        ++interior;
      }
    }
    EXPECT_GT(interior, 0);
  }
}

TEST(PlantingaVegter, RejectsOtherDimensions) {
  for (int d : {2, 4}) {
    absl::StatusOr<SimplexMesh> t = TriangulatePlantingaVegter(Balanced(GeneratorKind::kRandom, 3, 1, d));
    EXPECT_EQ(t.status().code(), absl::StatusCode::kInvalidArgument) << d;
  }
}

TEST(PlantingaVegter, RejectsUnbalancedAndInvalid) {
  absl::StatusOr<CubeMesh> raw = GenerateCubeMesh(3, GeneratorKind::kPoint, 6, 1);
  ASSERT_TRUE(raw.ok());
  ASSERT_FALSE(IsBalanced(*raw, Connectivity::kEdge));
  absl::StatusOr<SimplexMesh> t = TriangulatePlantingaVegter(*raw);
  EXPECT_EQ(t.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(t.status().message().find("balanced"), std::string::npos) << t.status();

  CubeMesh gap = Balanced(GeneratorKind::kUniform, 2);
  gap.cubes.pop_back();
  EXPECT_EQ(TriangulatePlantingaVegter(gap).status().code(), absl::StatusCode::kInvalidArgument);
}

// Table 1 reports |Sigma_p| about 10% below |Sigma_h|. Measured here on the
// balanced sphere octree, against both Sigma_h variants.
TEST(PlantingaVegter, CountsAgainstSigmaH) {
  const CubeMesh cubes = Balanced(GeneratorKind::kSphere, 7);
  absl::StatusOr<SimplexMesh> p = TriangulatePlantingaVegter(cubes);
  absl::StatusOr<SimplexMesh> h = Triangulate(cubes);
  TriangulateOptions every;
  every.refine_every_cube_centre = true;
  absl::StatusOr<SimplexMesh> hc = Triangulate(cubes, every);
  ASSERT_TRUE(p.ok() && h.ok() && hc.ok());
  ExpectValid(cubes);
  const double n = static_cast<double>(cubes.cubes.size());
  std::printf(
      "sphere octree level 7, edge-balanced: %zu cubes, %zu corners\n"
      "  Sigma_p:                  %zu vertices, %zu tets (%.2f per cube)\n"
      "  Sigma_h (Algorithm 2):    %zu vertices, %zu tets (%.2f per cube)\n"
      "  Sigma_h (every centre):   %zu vertices, %zu tets (%.2f per cube)\n"
      "  |Sigma_p| / |Sigma_h| = %.3f (Algorithm 2), %.3f (every centre);"
      " Table 1: 0.89-0.98\n",
      cubes.cubes.size(), p->num_vertices() - cubes.cubes.size(), p->num_vertices(),
      p->num_simplices(), p->num_simplices() / n, h->num_vertices(), h->num_simplices(),
      h->num_simplices() / n, hc->num_vertices(), hc->num_simplices(),
      hc->num_simplices() / n, double(p->num_simplices()) / h->num_simplices(),
      double(p->num_simplices()) / hc->num_simplices());
  // Every cube has its centre in Sigma_p, so it needs at least 12 tets per
  // cube, as the every-centre variant of Sigma_h does.
  EXPECT_LT(p->num_simplices(), hc->num_simplices());
}

}  // namespace
}  // namespace diamesh
