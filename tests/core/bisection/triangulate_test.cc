#include "core/bisection/triangulate.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/container/flat_hash_set.h"
#include "core/bisection/diamond.h"
#include "core/cubes/balance.h"
#include "core/cubes/cube_mesh_generators.h"
#include "core/cubes/vertex_cache.h"
#include "core/validate/validate.h"

namespace diamesh {
namespace {

CubeMesh Balanced(int d, GeneratorKind kind, int level, uint64_t seed = 1) {
  absl::StatusOr<CubeMesh> m = GenerateCubeMesh(d, kind, level, seed);
  EXPECT_TRUE(m.ok()) << m.status();
  return Balance(*m, Connectivity::kEdge);
}

void ExpectValid(const CubeMesh& cubes) {
  absl::StatusOr<SimplexMesh> t = Triangulate(cubes);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_TRUE(CheckConforming(*t).ok()) << CheckConforming(*t);
  EXPECT_TRUE(CheckVolume(*t).ok()) << CheckVolume(*t);
  EXPECT_TRUE(CheckTheorem51(*t, cubes.cubes.size()).ok());
  EXPECT_LE(CountShapeClasses(*t), cubes.dim);
  EXPECT_LE(MaxValence(*t), Factorial(cubes.dim) << cubes.dim);
  EXPECT_EQ(static_cast<int64_t>(t->num_simplices()), ClosedFormSimplexCount(cubes));
}

class TriangulateDims : public ::testing::TestWithParam<int> {};

TEST_P(TriangulateDims, UniformGivesKuhnCount) {
  const int d = GetParam();
  const CubeMesh cubes = Balanced(d, GeneratorKind::kUniform, d <= 3 ? 3 : 2);
  absl::StatusOr<SimplexMesh> t = Triangulate(cubes);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_EQ(t->num_simplices(), cubes.cubes.size() * Factorial(d));
  ExpectValid(cubes);
}

TEST_P(TriangulateDims, PointCascade) {
  const int d = GetParam();
  ExpectValid(Balanced(d, GeneratorKind::kPoint, d <= 3 ? 6 : (d == 4 ? 4 : 3)));
}

TEST_P(TriangulateDims, RandomSeeds) {
  const int d = GetParam();
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    ExpectValid(Balanced(d, GeneratorKind::kRandom, d <= 3 ? 5 : (d == 4 ? 3 : 2), seed));
  }
}

INSTANTIATE_TEST_SUITE_P(D, TriangulateDims, ::testing::Values(2, 3, 4, 5));

// ---------------------------------------------------------------------------
// Property tests.

// A simplex as its sorted packed vertices (unused entries are zero).
using Key = std::array<uint64_t, kMaxDim + 1>;

Key SortedKeys(const SimplexMesh& t, size_t s) {
  Key k{};
  for (int v = 0; v <= t.dim; ++v) k[v] = PackPoint(t.dim, t.vertex(t.simplex(s)[v]));
  std::sort(k.begin(), k.end());  // the zero padding sorts first
  return k;
}

Key SortedKeys(int d, const SimplexPoints& sp) {
  Key k{};
  for (int v = 0; v <= d; ++v) k[v] = PackPoint(d, sp[v]);
  std::sort(k.begin(), k.end());
  return k;
}

// Finds the cube holding a simplex, from its centroid (interior to the
// simplex, hence to its cube).
class CubeLocator {
 public:
  explicit CubeLocator(const CubeMesh& m) : d_(m.dim), max_level_(MaxLevelOf(m)) {
    for (size_t i = 0; i < m.cubes.size(); ++i) {
      index_.emplace(std::make_pair(m.cubes[i].level,
                                    MortonEncode(d_, m.cubes[i].level, m.cubes[i].pos)),
                     i);
    }
  }
  // -1 when no cube holds the centroid.
  int64_t Locate(const SimplexMesh& t, size_t s) const {
    uint64_t sum[kMaxDim] = {};
    for (int v = 0; v <= d_; ++v) {
      const Point p = t.vertex(t.simplex(s)[v]);
      for (int k = 0; k < d_; ++k) sum[k] += p[k];
    }
    for (int l = 0; l <= max_level_; ++l) {
      Point p{};
      const uint64_t div = static_cast<uint64_t>(d_ + 1) << (t.grid - l);
      for (int k = 0; k < d_; ++k) p[k] = static_cast<uint32_t>(sum[k] / div);
      auto it = index_.find(std::make_pair(l, MortonEncode(d_, l, p)));
      if (it != index_.end()) return static_cast<int64_t>(it->second);
    }
    return -1;
  }

 private:
  int d_, max_level_;
  absl::flat_hash_map<std::pair<int, uint64_t>, size_t> index_;
};

// The simplices of each cube (index into cubes.cubes per simplex).
std::vector<int64_t> CubeOfEachSimplex(const CubeMesh& cubes, const SimplexMesh& t) {
  const CubeLocator loc(cubes);
  std::vector<int64_t> out(t.num_simplices());
  for (size_t s = 0; s < t.num_simplices(); ++s) out[s] = loc.Locate(t, s);
  return out;
}

bool InCube(const SimplexMesh& t, size_t s, const Cube& c) {
  for (int v = 0; v <= t.dim; ++v) {
    const Point p = t.vertex(t.simplex(s)[v]);
    for (int k = 0; k < t.dim; ++k) {
      const uint32_t lo = c.pos[k] << (t.grid - c.level);
      const uint32_t hi = (c.pos[k] + 1) << (t.grid - c.level);
      if (p[k] < lo || p[k] > hi) return false;
    }
  }
  return true;
}

// The vertices: on the grid MaxLevelOf + 1, distinct, all used, and every
// cube corner (VertexCache, Algorithm 1) among them.
void ExpectVertices(const CubeMesh& cubes, const SimplexMesh& t) {
  const int d = cubes.dim;
  ASSERT_EQ(t.dim, d);
  ASSERT_EQ(t.grid, MaxLevelOf(cubes) + 1);
  absl::flat_hash_set<uint64_t> seen;
  for (size_t v = 0; v < t.num_vertices(); ++v) {
    ASSERT_TRUE(seen.insert(PackPoint(d, t.vertex(v))).second) << "vertex " << v << " repeated";
  }
  std::vector<bool> used(t.num_vertices(), false);
  for (uint32_t v : t.simplices) used[v] = true;
  for (size_t v = 0; v < used.size(); ++v) ASSERT_TRUE(used[v]) << "vertex " << v << " unused";
  const VertexCache cache = VertexCache::Build(cubes, t.grid);
  ASSERT_LE(cache.size(), t.num_vertices());
  for (size_t v = 0; v < cache.size(); ++v) {
    ASSERT_TRUE(seen.contains(cache.keys()[v])) << "corner " << v << " is not a vertex";
  }
}

// Every simplex is an RSB simplex of the diamond that cell_data names: its
// spine is (vertex 0, vertex d - class), the spine's midpoint is a diamond
// centre of that class, and the simplex is one of that diamond's. Its level
// is the level of the cube that holds it. Also checks CountDiamonds.
void ExpectRsbSimplices(const CubeMesh& cubes, const SimplexMesh& t) {
  const int d = t.dim;
  ASSERT_EQ(t.level.size(), t.num_simplices());
  ASSERT_EQ(t.diamond_class.size(), t.num_simplices());
  const std::vector<int64_t> cube_of = CubeOfEachSimplex(cubes, t);
  absl::flat_hash_map<uint64_t, absl::flat_hash_set<Key>> diamonds;
  for (size_t s = 0; s < t.num_simplices(); ++s) {
    const int cls = t.diamond_class[s];
    ASSERT_LT(cls, d);
    const Point a = t.vertex(t.simplex(s)[0]);
    const Point b = t.vertex(t.simplex(s)[d - cls]);
    Point mid{};
    for (int k = 0; k < d; ++k) {
      ASSERT_EQ((a[k] + b[k]) % 2, 0u) << "simplex " << s;
      mid[k] = (a[k] + b[k]) / 2;
    }
    const std::optional<Diamond> dm = Diamond::FromCentre(d, t.grid, mid);
    ASSERT_TRUE(dm.has_value()) << "simplex " << s;
    ASSERT_EQ(dm->cls(), cls) << "simplex " << s;
    // The spine's ends, in the order that orients the simplex positively.
    const auto [top, bottom] = dm->Spine();
    ASSERT_TRUE((top == a && bottom == b) || (top == b && bottom == a)) << "simplex " << s;
    ASSERT_GT(SignedScaledVolume(t, s), 0) << "simplex " << s << " is negatively oriented";
    auto [it, inserted] = diamonds.try_emplace(PackPoint(d, mid));
    if (inserted) {
      dm->ForEachSimplex([&](int, const Point&, const SimplexPoints& sp) {
        it->second.insert(SortedKeys(d, sp));
      });
    }
    ASSERT_TRUE(it->second.count(SortedKeys(t, s))) << "simplex " << s << " is not in its diamond";
    // The holding cube.
    ASSERT_GE(cube_of[s], 0) << "simplex " << s << " is in no cube";
    const Cube& c = cubes.cubes[cube_of[s]];
    ASSERT_TRUE(InCube(t, s, c)) << "simplex " << s << " leaves its cube";
    // Its level is its diamond's cube level: the holding cube's, or that of
    // a half-size cube (a refined edge's children, of class 0).
    ASSERT_EQ(t.level[s], dm->cube_level()) << "simplex " << s;
    ASSERT_TRUE(dm->cube_level() == c.level || (dm->cube_level() == c.level + 1 && cls == 0))
        << "simplex " << s;
  }
  EXPECT_EQ(CountDiamonds(t), static_cast<int64_t>(diamonds.size()));
}

// Per cube: between d! and 2^d d! simplices.
void ExpectPerCubeCounts(const CubeMesh& cubes, const SimplexMesh& t, int64_t lo) {
  const int d = cubes.dim;
  const std::vector<int64_t> cube_of = CubeOfEachSimplex(cubes, t);
  std::vector<int64_t> count(cubes.cubes.size(), 0);
  for (int64_t c : cube_of) {
    ASSERT_GE(c, 0);
    ++count[c];
  }
  for (size_t c = 0; c < count.size(); ++c) {
    ASSERT_GE(count[c], lo) << CubeToString(d, cubes.cubes[c]);
    ASSERT_LE(count[c], Factorial(d) << d) << CubeToString(d, cubes.cubes[c]);
  }
}

struct Case {
  GeneratorKind kind;
  int level;
  uint64_t seed;
};

std::vector<Case> SweepCases(int d) {
  using G = GeneratorKind;
  switch (d) {
    case 2:
      return {{G::kRandom, 6, 1}, {G::kRandom, 6, 2}, {G::kRandom, 6, 3}, {G::kRandom, 6, 5},
              {G::kPoint, 8, 1},  {G::kPoint, 8, 2},  {G::kPoint, 8, 3},  {G::kSphere, 6, 1},
              {G::kSphere, 7, 1}};
    case 3:
      return {{G::kRandom, 4, 1}, {G::kRandom, 4, 2}, {G::kRandom, 4, 3}, {G::kRandom, 4, 5},
              {G::kPoint, 6, 1},  {G::kPoint, 6, 2},  {G::kPoint, 6, 3},  {G::kSphere, 4, 1}};
    case 4:
      return {{G::kRandom, 3, 1}, {G::kRandom, 3, 3}, {G::kPoint, 4, 1}, {G::kPoint, 4, 2},
              {G::kSphere, 3, 1}};
    default:
      // 5D: the sphere needs level 3 (3.5M simplices, too slow here; at
      // level 2 it is the uniform mesh). Point level 3 is PointCascade's.
      return {{G::kRandom, 2, 1}, {G::kRandom, 2, 4}, {G::kPoint, 2, 1}};
  }
}

std::string CaseName(int d, const Case& c) {
  return "d=" + std::to_string(d) + " kind=" + std::to_string(static_cast<int>(c.kind)) +
         " level=" + std::to_string(c.level) + " seed=" + std::to_string(c.seed);
}

TEST_P(TriangulateDims, PropertySweep) {
  const int d = GetParam();
  for (const Case& c : SweepCases(d)) {
    SCOPED_TRACE(CaseName(d, c));
    const CubeMesh cubes = Balanced(d, c.kind, c.level, c.seed);
    ASSERT_TRUE(IsBalanced(cubes, Connectivity::kEdge));
    absl::StatusOr<SimplexMesh> t = Triangulate(cubes);
    ASSERT_TRUE(t.ok()) << t.status();
    EXPECT_TRUE(CheckConforming(*t).ok()) << CheckConforming(*t);
    EXPECT_TRUE(CheckVolume(*t).ok()) << CheckVolume(*t);
    EXPECT_TRUE(CheckTheorem51(*t, cubes.cubes.size()).ok())
        << CheckTheorem51(*t, cubes.cubes.size());
    EXPECT_LE(CountShapeClasses(*t), d);
    EXPECT_LE(MaxValence(*t), Factorial(d) << d);
    EXPECT_EQ(static_cast<int64_t>(t->num_simplices()), ClosedFormSimplexCount(cubes));
    if (d <= 3) {  // the same checks again, as one call (slow in 4D/5D)
      const absl::Status all = CheckTriangulation(*t, cubes.cubes.size());
      EXPECT_TRUE(all.ok()) << all;
    }
    ExpectVertices(cubes, *t);
    ExpectRsbSimplices(cubes, *t);
    ExpectPerCubeCounts(cubes, *t, Factorial(d));
  }
}

TEST_P(TriangulateDims, UniformValenceReachesBoundAndCubesAreDiamonds) {
  const int d = GetParam();
  const CubeMesh cubes = Balanced(d, GeneratorKind::kUniform, 2);
  absl::StatusOr<SimplexMesh> t = Triangulate(cubes);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_EQ(t->num_simplices(), cubes.cubes.size() * Factorial(d));
  // 8, 48, 384, 3840: the even interior vertices are a spine end of all
  // 2^d cubes around them.
  const int64_t bound = Factorial(d) << d;
  EXPECT_EQ(MaxValence(*t), bound);
  EXPECT_EQ(CountDiamonds(*t), static_cast<int64_t>(cubes.cubes.size()));
  if (d <= 4) {
    EXPECT_EQ(CountShapeClasses(*t), 1);
  }
  for (uint8_t cls : t->diamond_class) ASSERT_EQ(cls, 0);
  // No Steiner vertices: only the (2^2+1)^d grid points.
  int64_t n = 1;
  for (int k = 0; k < d; ++k) n *= 5;
  EXPECT_EQ(static_cast<int64_t>(t->num_vertices()), n);
}

TEST(Triangulate, ValenceBoundValues) {
  const int64_t want[] = {8, 48, 384, 3840};
  for (int d = 2; d <= 5; ++d) EXPECT_EQ(Factorial(d) << d, want[d - 2]);
}

// Level 2 everywhere, level 3 in the cubes around a target cube T at
// (1, ..., 1) (so every edge-neighbour of T is refined).
CubeMesh SurroundedCube(int d, const Cube& target) {
  absl::StatusOr<CubeMesh> m = RefineWhile(d, 3, [&](const Cube& c) {
    if (c.level < 2) return true;
    if (c == target) return false;
    for (int k = 0; k < d; ++k) {
      if (std::abs(static_cast<int>(c.pos[k]) - static_cast<int>(target.pos[k])) > 1) return false;
    }
    return true;
  });
  EXPECT_TRUE(m.ok());
  return *m;
}

TEST_P(TriangulateDims, CubeWithAllEdgeNeighboursRefinedIsFullySubdivided) {
  const int d = GetParam();
  Cube target{2, {}};
  for (int k = 0; k < d; ++k) target.pos[k] = 1;
  const CubeMesh cubes = SurroundedCube(d, target);
  ASSERT_TRUE(ValidateCubeMesh(cubes).ok());
  ASSERT_TRUE(IsBalanced(cubes, Connectivity::kEdge));
  absl::StatusOr<SimplexMesh> t = Triangulate(cubes);
  ASSERT_TRUE(t.ok()) << t.status();
  int64_t inside = 0;
  std::set<int> classes_inside;
  for (size_t s = 0; s < t->num_simplices(); ++s) {
    if (InCube(*t, s, target)) {
      ++inside;
      classes_inside.insert(t->diamond_class[s]);
    }
  }
  EXPECT_EQ(inside, Factorial(d) << d);
  // Every face of T is refined, edges included, so T is the fully
  // subdivided cube: the Kuhn simplices (class 0) of its 2^d children.
  EXPECT_EQ(classes_inside, (std::set<int>{0}));
  std::set<Key> want, got;
  for (unsigned j = 0; j < (1u << d); ++j) {
    const Cube child = ChildCube(d, target, j);
    Point centre{};
    for (int k = 0; k < d; ++k) centre[k] = 2 * child.pos[k] + 1;  // grid 4
    for (const SimplexPoints& sp : Diamond::FromCentre(d, t->grid, centre)->Simplices()) {
      want.insert(SortedKeys(d, sp));
    }
  }
  for (size_t s = 0; s < t->num_simplices(); ++s) {
    if (InCube(*t, s, target)) got.insert(SortedKeys(*t, s));
  }
  EXPECT_EQ(got, want);
  EXPECT_EQ(static_cast<int64_t>(t->num_simplices()), ClosedFormSimplexCount(cubes));
  if (d <= 4) {  // 5D: about a million simplices; the sweep checks 5D.
    EXPECT_TRUE(CheckConforming(*t).ok()) << CheckConforming(*t);
    EXPECT_TRUE(CheckVolume(*t).ok()) << CheckVolume(*t);
  }
}

TEST(Triangulate, HandChecked2D) {
  // The four level-1 quadrants, the lower-left one split once more. The
  // quadrants (1,0) and (0,1) each have one refined edge: centre and edge
  // refined, 5 triangles; (1,1) is Kuhn (2); the level-2 cubes are Kuhn.
  CubeMesh m{2, {}};
  for (unsigned j = 0; j < 4; ++j) m.cubes.push_back(ChildCube(2, Cube{1, {0, 0}}, j));
  m.cubes.push_back(Cube{1, {1, 0}});
  m.cubes.push_back(Cube{1, {0, 1}});
  m.cubes.push_back(Cube{1, {1, 1}});
  ASSERT_TRUE(ValidateCubeMesh(m).ok()) << ValidateCubeMesh(m);
  absl::StatusOr<SimplexMesh> t = Triangulate(m);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_EQ(t->num_simplices(), 4u * 2 + 5 + 5 + 2);
  EXPECT_EQ(ClosedFormSimplexCount(m), 20);
  // Vertices: the 3x3 corners of the quadrants, 5 more corners of the
  // level-2 cubes, and the centres of (1,0) and (0,1).
  EXPECT_EQ(t->num_vertices(), 9u + 5u + 2u);
  EXPECT_TRUE(CheckTriangulation(*t, m.cubes.size()).ok()) << CheckTriangulation(*t, m.cubes.size());
  const std::vector<int64_t> cube_of = CubeOfEachSimplex(m, *t);
  std::vector<int> per_cube(m.cubes.size(), 0);
  for (int64_t c : cube_of) ++per_cube[c];
  EXPECT_EQ(per_cube, (std::vector<int>{2, 2, 2, 2, 5, 5, 2}));
}

TEST_P(TriangulateDims, ShapeClassesOnPointCascade) {
  const int d = GetParam();
  const CubeMesh cubes = Balanced(d, GeneratorKind::kPoint, d <= 3 ? 6 : (d == 4 ? 4 : 2));
  absl::StatusOr<SimplexMesh> t = Triangulate(cubes);
  ASSERT_TRUE(t.ok()) << t.status();
  // In 2D all RSB triangles are isosceles right triangles.
  EXPECT_EQ(CountShapeClasses(*t), d == 2 ? 1 : d);
  // Every diamond class is present.
  std::set<int> classes(t->diamond_class.begin(), t->diamond_class.end());
  EXPECT_EQ(static_cast<int>(classes.size()), d);
}

TEST(Triangulate, RejectsUnbalancedAndInvalidMeshes) {
  for (int d = 2; d <= 4; ++d) {
    absl::StatusOr<CubeMesh> m = GenerateCubeMesh(d, GeneratorKind::kPoint, d == 2 ? 6 : 4);
    ASSERT_TRUE(m.ok());
    ASSERT_FALSE(IsBalanced(*m, Connectivity::kEdge));
    absl::StatusOr<SimplexMesh> t = Triangulate(*m);
    ASSERT_FALSE(t.ok());
    EXPECT_EQ(t.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(t.status().message().find("not edge-balanced"), std::string::npos)
        << t.status();
  }
  // 3D: face-balanced but not edge-balanced is rejected too. A level-1
  // cube touching level-3 cubes along an edge only.
  CubeMesh e{3, {}};
  for (unsigned j = 0; j < 8; ++j) {
    const Cube c = ChildCube(3, Cube{}, j);
    if (j != 7) {
      e.cubes.push_back(c);
      continue;
    }
    for (unsigned i = 0; i < 8; ++i) {
      const Cube g = ChildCube(3, c, i);
      if (i != 0) {
        e.cubes.push_back(g);
      } else {
        for (unsigned h = 0; h < 8; ++h) e.cubes.push_back(ChildCube(3, g, h));
      }
    }
  }
  ASSERT_TRUE(ValidateCubeMesh(e).ok());
  const CubeMesh face = Balance(e, Connectivity::kFace);
  ASSERT_FALSE(IsBalanced(face, Connectivity::kEdge));
  absl::StatusOr<SimplexMesh> t = Triangulate(face);
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.status().message().find("not edge-balanced"), std::string::npos) << t.status();
  EXPECT_TRUE(Triangulate(Balance(e, Connectivity::kEdge)).ok());
  // Invalid meshes.
  CubeMesh gap = Balanced(2, GeneratorKind::kUniform, 2);
  gap.cubes.pop_back();
  EXPECT_EQ(Triangulate(gap).status().code(), absl::StatusCode::kInvalidArgument);
  CubeMesh bad_dim = Balanced(2, GeneratorKind::kUniform, 1);
  bad_dim.dim = 7;
  EXPECT_EQ(Triangulate(bad_dim).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST_P(TriangulateDims, RefineEveryCubeCentreVariant) {
  const int d = GetParam();
  TriangulateOptions opts;
  opts.refine_every_cube_centre = true;
  std::vector<CubeMesh> inputs = {
      Balanced(d, GeneratorKind::kUniform, d <= 3 ? 3 : (d == 4 ? 2 : 1)),
      Balanced(d, GeneratorKind::kPoint, d <= 3 ? 5 : (d == 4 ? 3 : 2)),
  };
  if (d <= 4) inputs.push_back(Balanced(d, GeneratorKind::kRandom, d <= 3 ? 4 : 2, 3));
  for (const CubeMesh& cubes : inputs) {
    absl::StatusOr<SimplexMesh> t = Triangulate(cubes, opts);
    ASSERT_TRUE(t.ok()) << t.status();
    EXPECT_EQ(static_cast<int64_t>(t->num_simplices()), ClosedFormSimplexCount(cubes, true));
    const absl::Status all = CheckTriangulation(*t, cubes.cubes.size());
    EXPECT_TRUE(all.ok()) << all;
    ExpectPerCubeCounts(cubes, *t, 2 * Factorial(d));
    ExpectRsbSimplices(cubes, *t);
    // Never fewer simplices than Algorithm 2 as written.
    absl::StatusOr<SimplexMesh> plain = Triangulate(cubes);
    ASSERT_TRUE(plain.ok());
    EXPECT_GE(t->num_simplices(), plain->num_simplices());
  }
  // Uniform: every cube has its centre refined, 2 d! each.
  absl::StatusOr<SimplexMesh> u = Triangulate(inputs[0], opts);
  ASSERT_TRUE(u.ok());
  EXPECT_EQ(u->num_simplices(), inputs[0].cubes.size() * 2 * Factorial(d));
}

TEST_P(TriangulateDims, DeterministicAndOptionsAgree) {
  const int d = GetParam();
  const CubeMesh cubes = Balanced(d, GeneratorKind::kRandom, d <= 3 ? 4 : 2, 5);
  absl::StatusOr<SimplexMesh> a = Triangulate(cubes);
  absl::StatusOr<SimplexMesh> b = Triangulate(cubes);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->grid, b->grid);
  EXPECT_EQ(a->coords, b->coords);
  EXPECT_EQ(a->simplices, b->simplices);
  EXPECT_EQ(a->level, b->level);
  EXPECT_EQ(a->diamond_class, b->diamond_class);
  // Without cell data / without validation: the same mesh.
  TriangulateOptions no_cells;
  no_cells.cell_data = false;
  absl::StatusOr<SimplexMesh> c = Triangulate(cubes, no_cells);
  ASSERT_TRUE(c.ok());
  EXPECT_TRUE(c->level.empty());
  EXPECT_TRUE(c->diamond_class.empty());
  EXPECT_EQ(c->coords, a->coords);
  EXPECT_EQ(c->simplices, a->simplices);
  TriangulateOptions no_validate;
  no_validate.validate = false;
  absl::StatusOr<SimplexMesh> v = Triangulate(cubes, no_validate);
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(v->simplices, a->simplices);
  EXPECT_EQ(v->coords, a->coords);
}

}  // namespace
}  // namespace diamesh

namespace diamesh {
namespace {

// d = 6 has 3^6 = 729 local points per cube: more than a byte indexes.
TEST(Triangulate6D, ConformingWithExactVolume) {
  // One refined cube among uniform level-1 cubes: every kind of face.
  CubeMesh cubes = *GenerateCubeMesh(6, GeneratorKind::kUniform, 1);
  const Cube split = cubes.cubes[0];
  cubes.cubes.erase(cubes.cubes.begin());
  for (unsigned j = 0; j < 64; ++j) cubes.cubes.push_back(ChildCube(6, split, j));
  ASSERT_TRUE(IsBalanced(cubes, Connectivity::kEdge));
  absl::StatusOr<SimplexMesh> t = Triangulate(cubes);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_TRUE(CheckConforming(*t).ok()) << CheckConforming(*t);
  EXPECT_TRUE(CheckVolume(*t).ok()) << CheckVolume(*t);
  EXPECT_EQ(static_cast<int64_t>(t->num_simplices()), ClosedFormSimplexCount(cubes));
  EXPECT_LE(CountShapeClasses(*t), 6);
}

}  // namespace
}  // namespace diamesh

namespace diamesh {
namespace {

// The finest levels: coordinates use every bit of PackPoint's fields.
TEST(Triangulate, DeepestLevels) {
  for (int d = 2; d <= 5; ++d) {
    SCOPED_TRACE("d=" + std::to_string(d));
    // A cascade towards the domain corner at the origin, to MaxLevel(d).
    absl::StatusOr<CubeMesh> corner = RefineWhile(d, MaxLevel(d), [d](const Cube& c) {
      for (int k = 0; k < d; ++k) {
        if (c.pos[k] != 0) return false;
      }
      return true;
    });
    ASSERT_TRUE(corner.ok());
    std::vector<CubeMesh> inputs = {Balance(*corner, Connectivity::kEdge)};
    if (d <= 3) inputs.push_back(Balanced(d, GeneratorKind::kPoint, MaxLevel(d)));
    for (const CubeMesh& cubes : inputs) {
      ASSERT_EQ(MaxLevelOf(cubes), MaxLevel(d));
      absl::StatusOr<SimplexMesh> t = Triangulate(cubes);
      ASSERT_TRUE(t.ok()) << t.status();
      EXPECT_EQ(t->grid, MaxGridLevel(d));
      EXPECT_EQ(static_cast<int64_t>(t->num_simplices()), ClosedFormSimplexCount(cubes));
      EXPECT_TRUE(CheckVolume(*t).ok()) << CheckVolume(*t);
      if (d <= 4) {
        EXPECT_TRUE(CheckConforming(*t).ok()) << CheckConforming(*t);
        EXPECT_LE(CountShapeClasses(*t), d);
      }
    }
  }
}

// d = 6 = kMaxDim, uniform: every simplex non-degenerate (3^6 = 729 local
// points per cube, more than a uint8_t indexes).
TEST(Triangulate, SixDimensionsUniform) {
  const CubeMesh uniform = Balanced(6, GeneratorKind::kUniform, 1);
  absl::StatusOr<SimplexMesh> t = Triangulate(uniform);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_EQ(t->num_simplices(), 64u * 720);
  EXPECT_TRUE(CheckConforming(*t).ok()) << CheckConforming(*t);
  EXPECT_TRUE(CheckVolume(*t).ok()) << CheckVolume(*t);
  EXPECT_EQ(CountShapeClasses(*t), 1);
  EXPECT_EQ(MaxValence(*t), Factorial(6) << 6);  // the all-odd centre vertex
}

}  // namespace
}  // namespace diamesh
