#include "core/surface/isosurface.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/baseline/plantinga_vegter.h"
#include "core/bisection/triangulate.h"
#include "core/cubes/balance.h"
#include "core/cubes/cube_mesh_generators.h"
#include "core/field/field_interpolation.h"
#include "core/validate/validate.h"

namespace diamesh {
namespace {

constexpr double kRadius = 0.3;

// The sphere's signed distance, negative inside (as synthetic_fields' kSphere).
double SphereSdf(const double* x, int d) {
  double s = 0;
  for (int k = 0; k < d; ++k) s += (x[k] - 0.5) * (x[k] - 0.5);
  return std::sqrt(s) - kRadius;
}
double Sphere3(const double* x) { return SphereSdf(x, 3); }
double Sphere2(const double* x) { return SphereSdf(x, 2); }

CubeMesh Balanced(int d, GeneratorKind kind, int level, uint64_t seed = 1) {
  absl::StatusOr<CubeMesh> m = GenerateCubeMesh(d, kind, level, seed);
  EXPECT_TRUE(m.ok()) << m.status();
  return Balance(*m, Connectivity::kEdge);
}

// An octree adapted to the field: a cube is refined while it meets the
// isosurface (the SDF at its centre is within half its diagonal) and its
// level is below 6 on the left half (x < 0.5) or 4 on the right, so the
// surface crosses level transitions. Edge-balanced.
CubeMesh Adapted(int d) {
  absl::StatusOr<CubeMesh> m = RefineWhile(d, 6, [d](const Cube& c) {
    const double side = std::ldexp(1.0, -c.level);
    double x[kMaxDim] = {};
    for (int k = 0; k < d; ++k) x[k] = (c.pos[k] + 0.5) * side;
    const int cap = x[0] < 0.5 ? 6 : 4;
    return c.level < cap && std::abs(SphereSdf(x, d)) <= 0.5 * side * std::sqrt(double(d));
  });
  EXPECT_TRUE(m.ok()) << m.status();
  return Balance(*m, Connectivity::kEdge);
}

SimplexMesh OneTet() {
  SimplexMesh m;
  m.dim = 3;
  m.grid = 1;
  m.coords = {0, 0, 0, 2, 0, 0, 0, 2, 0, 0, 0, 2};
  m.simplices = {0, 1, 2, 3};
  return m;
}

std::array<double, 3> Pt(const TriangleMesh& s, uint32_t v) {
  return {s.points[v * 3], s.points[v * 3 + 1], s.points[v * 3 + 2]};
}

std::array<double, 3> Normal(const TriangleMesh& s, size_t t) {
  const auto a = Pt(s, s.triangles[t * 3]), b = Pt(s, s.triangles[t * 3 + 1]),
             c = Pt(s, s.triangles[t * 3 + 2]);
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  return {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
}

// The volume enclosed by a closed, outward-oriented surface.
double EnclosedVolume(const TriangleMesh& s) {
  double vol = 0;
  for (size_t t = 0; t < s.num_cells(); ++t) {
    const auto a = Pt(s, s.triangles[t * 3]), n = Normal(s, t);
    vol += (a[0] * n[0] + a[1] * n[1] + a[2] * n[2]) / 6.0;
  }
  return vol;
}

TriangleMesh MustExtract(const SimplexMesh& m, const std::vector<float>& v, double iso) {
  absl::StatusOr<TriangleMesh> s = ExtractIsosurface(m, v, iso);
  EXPECT_TRUE(s.ok()) << s.status();
  return s.ok() ? *std::move(s) : TriangleMesh{};
}

// ---------------------------------------------------------------------------
// One tetrahedron.

TEST(MarchingTet, OneBelowGivesOneTriangleAtMidpoints) {
  const TriangleMesh s = MustExtract(OneTet(), {-1, 1, 1, 1}, 0.0);
  ASSERT_EQ(s.num_cells(), 1u);
  ASSERT_EQ(s.num_points(), 3u);
  std::set<std::array<double, 3>> pts;
  for (uint32_t v = 0; v < 3; ++v) pts.insert(Pt(s, v));
  EXPECT_EQ(pts, (std::set<std::array<double, 3>>{{0.5, 0, 0}, {0, 0.5, 0}, {0, 0, 0.5}}));
  // The normal points from below (the origin) towards above.
  const auto n = Normal(s, 0);
  EXPECT_GT(n[0] + n[1] + n[2], 0);
}

TEST(MarchingTet, OneAboveGivesOneTriangleFacingIt) {
  const TriangleMesh s = MustExtract(OneTet(), {1, -1, -1, -1}, 0.0);
  ASSERT_EQ(s.num_cells(), 1u);
  const auto n = Normal(s, 0);
  EXPECT_LT(n[0] + n[1] + n[2], 0);  // towards the origin, the above vertex
}

TEST(MarchingTet, TwoTwoGivesTwoTriangles) {
  const TriangleMesh s = MustExtract(OneTet(), {-1, -1, 1, 1}, 0.0);
  ASSERT_EQ(s.num_cells(), 2u);
  EXPECT_EQ(s.num_points(), 4u);
  for (size_t t = 0; t < 2; ++t) {
    const auto n = Normal(s, t);
    EXPECT_GT(n[1] + n[2], 0);  // the gradient is along (0, 1, 1)
    EXPECT_GT(n[0] * n[0] + n[1] * n[1] + n[2] * n[2], 0);
  }
  // The quad is planar here and both triangles lie in it: x-free normal.
  EXPECT_NEAR(Normal(s, 0)[0], 0, 1e-12);
}

TEST(MarchingTet, OrientationIndependentOfVertexOrder) {
  SimplexMesh m = OneTet();
  m.simplices = {0, 2, 1, 3};  // negatively oriented
  const TriangleMesh s = MustExtract(m, {-1, 1, 1, 1}, 0.0);
  ASSERT_EQ(s.num_cells(), 1u);
  const auto n = Normal(s, 0);
  EXPECT_GT(n[0] + n[1] + n[2], 0);
  const TriangleMesh q = MustExtract(m, {-1, 1, -1, 1}, 0.0);
  ASSERT_EQ(q.num_cells(), 2u);
  for (size_t t = 0; t < 2; ++t) {
    const auto nq = Normal(q, t);
    EXPECT_GT(nq[0] + nq[2] - nq[1], 0);  // gradient along (1, -1, 1)
  }
}

TEST(MarchingTet, IsoOutsideTheValuesGivesNothing) {
  EXPECT_EQ(MustExtract(OneTet(), {1, 2, 3, 4}, 10.0).num_cells(), 0u);
  EXPECT_EQ(MustExtract(OneTet(), {1, 2, 3, 4}, -10.0).num_cells(), 0u);
  EXPECT_EQ(MustExtract(OneTet(), {1, 2, 3, 4}, 10.0).num_points(), 0u);
}

TEST(MarchingTet, ValuesEqualToIsoCountAsAbove) {
  // All at iso: all above, nothing.
  EXPECT_EQ(MustExtract(OneTet(), {0, 0, 0, 0}, 0.0).num_cells(), 0u);
  // Iso at the minimum: the minimum vertex is above, so nothing either.
  EXPECT_EQ(MustExtract(OneTet(), {0, 1, 2, 3}, 0.0).num_cells(), 0u);
  // Iso at the maximum: one vertex above, a triangle with its points at
  // that vertex (t = 1), three distinct surface vertices.
  const TriangleMesh s = MustExtract(OneTet(), {-1, -1, -1, 0}, 0.0);
  ASSERT_EQ(s.num_cells(), 1u);
  EXPECT_EQ(s.num_points(), 3u);
  for (uint32_t v = 0; v < 3; ++v) EXPECT_EQ(Pt(s, v), (std::array<double, 3>{0, 0, 1}));
  // Three vertices at iso, one below: a proper triangle through them.
  const TriangleMesh t = MustExtract(OneTet(), {-2, 0, 0, 0}, 0.0);
  ASSERT_EQ(t.num_cells(), 1u);
  std::set<std::array<double, 3>> pts;
  for (uint32_t v = 0; v < 3; ++v) pts.insert(Pt(t, v));
  EXPECT_EQ(pts, (std::set<std::array<double, 3>>{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}));
}

TEST(MarchingTriangle, TwoDimensionsGiveSegments) {
  SimplexMesh m;
  m.dim = 2;
  m.grid = 1;
  m.coords = {0, 0, 2, 0, 0, 2};
  m.simplices = {0, 1, 2};
  const TriangleMesh s = MustExtract(m, {-1, 1, 1}, 0.0);
  EXPECT_EQ(s.dim, 2);
  ASSERT_EQ(s.num_cells(), 1u);
  ASSERT_EQ(s.num_points(), 2u);
  // Right-hand normal (dy, -dx) points towards above, away from the origin.
  const auto a = Pt(s, s.triangles[0]), b = Pt(s, s.triangles[1]);
  const double nx = b[1] - a[1], ny = -(b[0] - a[0]);
  EXPECT_GT(nx + ny, 0);
  EXPECT_EQ(a[2], 0.0);
  EXPECT_EQ(MustExtract(m, {-1, -1, 1}, 0.0).num_cells(), 1u);
  EXPECT_EQ(MustExtract(m, {1, 1, 1}, 0.0).num_cells(), 0u);
}

TEST(Marching, RejectsBadInput) {
  EXPECT_EQ(ExtractIsosurface(OneTet(), {1, 2, 3}, 0).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ExtractIsosurface(OneTet(), {1, 2, 3, NAN}, 0).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ExtractIsosurface(OneTet(), {1, 2, 3, 4}, INFINITY).status().code(),
            absl::StatusCode::kInvalidArgument);
  absl::StatusOr<SimplexMesh> t4 = Triangulate(Balanced(4, GeneratorKind::kUniform, 1));
  ASSERT_TRUE(t4.ok());
  EXPECT_EQ(ExtractIsosurface(*t4, std::vector<float>(t4->num_vertices(), 0.f), 0)
                .status().code(),
            absl::StatusCode::kInvalidArgument);
}

// ---------------------------------------------------------------------------
// Watertight on conforming meshes, cracked on the octree.

void ExpectClosedSphere(const TriangleMesh& s, const char* what) {
  const absl::Status st = CheckWatertight(s);
  EXPECT_TRUE(st.ok()) << what << ": " << st;
  const WatertightCensus c = CountWatertight(s, 0.0, 1.0);
  EXPECT_EQ(c.open_interior, 0) << what;
  EXPECT_EQ(c.boundary_single, 0) << what;  // the sphere is inside the domain
  EXPECT_EQ(c.non_manifold, 0) << what;
  EXPECT_EQ(c.misoriented, 0) << what;
  EXPECT_EQ(c.degenerate_cells, 0) << what;
  // Outward orientation and about the ball's volume (the inscribed
  // polyhedron of the coarse random octree is 7% short).
  const double ball = 4.0 / 3.0 * M_PI * kRadius * kRadius * kRadius;
  EXPECT_NEAR(EnclosedVolume(s), ball, 0.1 * ball) << what;
  EXPECT_LT(EnclosedVolume(s), ball) << what;  // linear interpolation of |x| is inside
  // Closed surface of genus 0: V - E + F = 2.
  EXPECT_EQ(int64_t(s.num_points()) - c.facets + int64_t(s.num_cells()), 2) << what;
}

struct Case {
  const char* name;
  CubeMesh cubes;
};

std::vector<Case> AdaptiveOctrees() {
  return {{"adapted", Adapted(3)},
          {"sphere generator, level 6", Balanced(3, GeneratorKind::kSphere, 6)},
          {"random, level 5", Balanced(3, GeneratorKind::kRandom, 5, 3)}};
}

TEST(Isosurface, SigmaHIsWatertight) {
  for (const Case& c : AdaptiveOctrees()) {
    absl::StatusOr<SimplexMesh> t = Triangulate(c.cubes);
    ASSERT_TRUE(t.ok()) << t.status();
    const TriangleMesh s = MustExtract(*t, SampleAtVertices(*t, Sphere3), 0.0);
    EXPECT_GT(s.num_cells(), 100u);
    ExpectClosedSphere(s, c.name);
  }
}

TEST(Isosurface, SigmaPIsWatertight) {
  for (const Case& c : AdaptiveOctrees()) {
    absl::StatusOr<SimplexMesh> t = TriangulatePlantingaVegter(c.cubes);
    ASSERT_TRUE(t.ok()) << t.status();
    const TriangleMesh s = MustExtract(*t, SampleAtVertices(*t, Sphere3), 0.0);
    EXPECT_GT(s.num_cells(), 100u);
    ExpectClosedSphere(s, c.name);
  }
}

TEST(Isosurface, OctreeCellByCellHasCracks) {
  for (const Case& c : AdaptiveOctrees()) {
    absl::StatusOr<TriangleMesh> s = ExtractIsosurfaceFromCubes(c.cubes, Sphere3, 0.0);
    ASSERT_TRUE(s.ok()) << s.status();
    const absl::Status st = CheckWatertight(*s);
    EXPECT_EQ(st.code(), absl::StatusCode::kFailedPrecondition) << c.name;
    EXPECT_NE(st.message().find("crack"), std::string::npos) << st;
    const WatertightCensus census = CountWatertight(*s, 0.0, 1.0);
    EXPECT_GT(census.open_interior, 0) << c.name;
    std::printf("octree C (%s, %zu cubes): %zu triangles, %lld crack edges "
                "(interior edges in one triangle)\n  first: %s\n",
                c.name, c.cubes.cubes.size(), s->num_cells(),
                static_cast<long long>(census.open_interior),
                std::string(st.message()).c_str());
  }
}

// The control: without T-junctions (a uniform octree) the same cell-by-cell
// extraction is watertight, so the cracks above come from the hanging nodes.
TEST(Isosurface, UniformOctreeCellByCellIsWatertight) {
  const CubeMesh cubes = Balanced(3, GeneratorKind::kUniform, 5);
  absl::StatusOr<TriangleMesh> s = ExtractIsosurfaceFromCubes(cubes, Sphere3, 0.0);
  ASSERT_TRUE(s.ok()) << s.status();
  ExpectClosedSphere(*s, "uniform octree");
}

TEST(Isosurface, TwoDimensionalCurves) {
  const CubeMesh cubes = Adapted(2);
  absl::StatusOr<SimplexMesh> t = Triangulate(cubes);
  ASSERT_TRUE(t.ok());
  const TriangleMesh s = MustExtract(*t, SampleAtVertices(*t, Sphere2), 0.0);
  EXPECT_TRUE(CheckWatertight(s).ok()) << CheckWatertight(s);
  const WatertightCensus c = CountWatertight(s, 0.0, 1.0);
  EXPECT_EQ(c.misoriented, 0);
  EXPECT_EQ(s.num_points(), s.num_cells());  // one closed curve
  absl::StatusOr<TriangleMesh> q = ExtractIsosurfaceFromCubes(cubes, Sphere2, 0.0);
  ASSERT_TRUE(q.ok());
  EXPECT_FALSE(CheckWatertight(*q).ok());
  EXPECT_GT(CountWatertight(*q, 0.0, 1.0).open_interior, 0);
}

// Quantized values hit iso exactly at many vertices: the symbolic
// perturbation keeps the surface a closed 2-manifold combinatorially.
TEST(Isosurface, ExactIsoValuesStayWatertight) {
  const CubeMesh cubes = Adapted(3);
  for (int variant = 0; variant < 2; ++variant) {
    absl::StatusOr<SimplexMesh> t =
        variant == 0 ? Triangulate(cubes) : TriangulatePlantingaVegter(cubes);
    ASSERT_TRUE(t.ok());
    std::vector<float> v = SampleAtVertices(*t, Sphere3);
    int64_t at_iso = 0;
    for (float& x : v) {
      x = std::round(x * 64.0f);
      at_iso += x == 0.0f;
    }
    EXPECT_GT(at_iso, 10);
    const TriangleMesh s = MustExtract(*t, v, 0.0);
    EXPECT_TRUE(CheckWatertight(s).ok()) << CheckWatertight(s);
    const WatertightCensus c = CountWatertight(s, 0.0, 1.0);
    EXPECT_EQ(c.open_interior + c.non_manifold + c.misoriented + c.degenerate_cells, 0);
    // No duplicated triangles.
    std::set<std::array<uint32_t, 3>> tris;
    for (size_t i = 0; i < s.num_cells(); ++i) {
      std::array<uint32_t, 3> k{s.triangles[i * 3], s.triangles[i * 3 + 1], s.triangles[i * 3 + 2]};
      std::sort(k.begin(), k.end());
      EXPECT_TRUE(tris.insert(k).second);
    }
  }
}

TEST(Isosurface, OpenSurfacesEndOnTheDomainBoundary) {
  // The plane x = 0.3 crosses the whole domain: its rim is on the boundary.
  const CubeMesh cubes = Adapted(3);
  absl::StatusOr<SimplexMesh> t = Triangulate(cubes);
  ASSERT_TRUE(t.ok());
  const TriangleMesh s =
      MustExtract(*t, SampleAtVertices(*t, [](const double* x) { return x[0] - 0.3; }), 0.0);
  EXPECT_TRUE(CheckWatertight(s).ok()) << CheckWatertight(s);
  EXPECT_GT(CountWatertight(s, 0.0, 1.0).boundary_single, 0);
  // With a smaller domain the rim is not on its boundary.
  EXPECT_FALSE(CheckWatertight(s, -1.0, 2.0).ok());
}

TEST(CheckWatertight, NamesTheBadEdge) {
  TriangleMesh s;
  s.points = {0.2, 0.2, 0.5, 0.8, 0.2, 0.5, 0.5, 0.8, 0.5};
  s.triangles = {0, 1, 2};
  const absl::Status st = CheckWatertight(s);
  EXPECT_EQ(st.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(st.message().find("edge 0-1"), std::string::npos) << st;
  s.triangles = {0, 1, 1};
  EXPECT_FALSE(CheckWatertight(s).ok());
}

// ---------------------------------------------------------------------------
// Writers.

TEST(Writers, PlyAndObj) {
  const TriangleMesh s = MustExtract(OneTet(), {-1, -1, 1, 1}, 0.0);
  std::ostringstream bin;
  ASSERT_TRUE(WritePly(s, bin).ok());
  const std::string b = bin.str();
  EXPECT_EQ(b.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  const size_t end = b.find("end_header\n");
  ASSERT_NE(end, std::string::npos);
  EXPECT_NE(b.find("element vertex 4\n"), std::string::npos);
  EXPECT_NE(b.find("element face 2\n"), std::string::npos);
  EXPECT_EQ(b.size() - (end + 11), 4 * 12 + 2 * 13);
  float x0;
  std::memcpy(&x0, b.data() + end + 11, 4);
  EXPECT_EQ(x0, static_cast<float>(s.points[0]));

  std::ostringstream ascii;
  ASSERT_TRUE(WritePly(s, ascii, PlyFormat::kAscii).ok());
  const std::string a = ascii.str();
  EXPECT_NE(a.find("format ascii 1.0\n"), std::string::npos);
  EXPECT_NE(a.find("\n3 "), std::string::npos);

  std::ostringstream obj;
  ASSERT_TRUE(WriteObj(s, obj).ok());
  std::istringstream in(obj.str());
  std::string line;
  int v = 0, f = 0;
  while (std::getline(in, line)) {
    v += line.rfind("v ", 0) == 0;
    f += line.rfind("f ", 0) == 0;
  }
  EXPECT_EQ(v, 4);
  EXPECT_EQ(f, 2);

  TriangleMesh seg;
  seg.dim = 2;
  seg.points = {0, 0, 0, 1, 0, 0};
  seg.triangles = {0, 1};
  std::ostringstream p2, o2;
  ASSERT_TRUE(WritePly(seg, p2, PlyFormat::kAscii).ok());
  EXPECT_NE(p2.str().find("element edge 1\n"), std::string::npos);
  EXPECT_NE(p2.str().find("\n0 1\n"), std::string::npos);
  ASSERT_TRUE(WriteObj(seg, o2).ok());
  EXPECT_NE(o2.str().find("\nl 1 2\n"), std::string::npos);

  std::ostringstream bad;
  bad.setstate(std::ios::badbit);
  EXPECT_EQ(WritePly(s, bad).code(), absl::StatusCode::kDataLoss);
}

}  // namespace
}  // namespace diamesh
