// Property tests for core/cubes/balance.h: Balance() against an independent
// brute-force reference (Moore's greedy algorithm), and the invariants of
// the balanced result.
#include "core/cubes/balance.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "core/cubes/cube_mesh_generators.h"
#include "core/grid/cube_mesh.h"

namespace diamesh {
namespace {

constexpr Connectivity kAllConnect[] = {Connectivity::kFace, Connectivity::kEdge,
                                        Connectivity::kVertex};

// ---------------------------------------------------------------------------
// Reference implementation, written independently of core/cubes/balance.cc.

// The closed box of a cube on the integer grid of level `scale`, per axis
// [lo, hi].
struct Box {
  int64_t lo[kMaxDim];
  int64_t hi[kMaxDim];
};

Box BoxOf(int d, int scale, const Cube& c) {
  Box b{};
  const int64_t side = int64_t{1} << (scale - c.level);
  for (int k = 0; k < d; ++k) {
    b.lo[k] = int64_t{c.pos[k]} * side;
    b.hi[k] = b.lo[k] + side;
  }
  return b;
}

// The dimension of the intersection of two closed boxes: -1 when empty,
// otherwise the number of axes on which the intersection has positive
// length.
int IntersectionDim(int d, const Box& a, const Box& b) {
  int dim = 0;
  for (int k = 0; k < d; ++k) {
    const int64_t lo = std::max(a.lo[k], b.lo[k]);
    const int64_t hi = std::min(a.hi[k], b.hi[k]);
    if (lo > hi) return -1;
    if (lo < hi) ++dim;
  }
  return dim;
}

// Written out from the definitions in balance.h, not MinContactDimension.
int RefMinContact(int d, Connectivity c) {
  switch (c) {
    case Connectivity::kFace: return d - 1;
    case Connectivity::kEdge: return 1;
    case Connectivity::kVertex: return 0;
  }
  return 0;
}

std::vector<Cube> Children(int d, const Cube& c) {
  std::vector<Cube> out;
  for (unsigned j = 0; j < (1u << d); ++j) {
    Cube ch;
    ch.level = c.level + 1;
    for (int k = 0; k < d; ++k) ch.pos[k] = 2 * c.pos[k] + ((j >> k) & 1u);
    out.push_back(ch);
  }
  return out;
}

// Finds a pair of neighbouring leaves whose levels differ by two or more;
// returns the index of the coarser one.
std::optional<size_t> RefFindUnbalanced(int d, const std::vector<Cube>& leaves,
                                        Connectivity connect) {
  int scale = 0;
  for (const Cube& c : leaves) scale = std::max(scale, c.level);
  const int min_contact = RefMinContact(d, connect);
  std::vector<Box> boxes;
  boxes.reserve(leaves.size());
  for (const Cube& c : leaves) boxes.push_back(BoxOf(d, scale, c));
  for (size_t a = 0; a < leaves.size(); ++a) {
    for (size_t b = 0; b < leaves.size(); ++b) {
      if (leaves[b].level < leaves[a].level + 2) continue;
      if (IntersectionDim(d, boxes[a], boxes[b]) >= min_contact) return a;
    }
  }
  return std::nullopt;
}

// Moore's greedy algorithm: while two neighbours differ by two or more
// levels, split the coarser one. Each pass splits every coarse cube that
// has such a neighbour (each of those splits is forced, so this is the
// same fixed point as splitting one at a time).
std::vector<Cube> RefBalance(int d, std::vector<Cube> leaves,
                             Connectivity connect) {
  const int min_contact = RefMinContact(d, connect);
  for (;;) {
    int scale = 0;
    for (const Cube& c : leaves) scale = std::max(scale, c.level);
    std::vector<Box> boxes;
    boxes.reserve(leaves.size());
    for (const Cube& c : leaves) boxes.push_back(BoxOf(d, scale, c));
    // Sort indices by decreasing level so the inner loop can stop early.
    std::vector<size_t> by_level(leaves.size());
    for (size_t i = 0; i < leaves.size(); ++i) by_level[i] = i;
    std::sort(by_level.begin(), by_level.end(), [&](size_t x, size_t y) {
      return leaves[x].level > leaves[y].level;
    });
    std::vector<bool> split(leaves.size(), false);
    bool any = false;
    for (size_t a = 0; a < leaves.size(); ++a) {
      for (size_t b : by_level) {
        if (leaves[b].level < leaves[a].level + 2) break;
        if (IntersectionDim(d, boxes[a], boxes[b]) >= min_contact) {
          split[a] = true;
          any = true;
          break;
        }
      }
    }
    if (!any) return leaves;
    std::vector<Cube> next;
    for (size_t i = 0; i < leaves.size(); ++i) {
      if (!split[i]) {
        next.push_back(leaves[i]);
      } else {
        for (const Cube& ch : Children(d, leaves[i])) next.push_back(ch);
      }
    }
    leaves = std::move(next);
  }
}

using CubeKey = std::tuple<int, Point>;

std::vector<CubeKey> Sorted(const std::vector<Cube>& cubes) {
  std::vector<CubeKey> keys;
  for (const Cube& c : cubes) keys.emplace_back(c.level, c.pos);
  std::sort(keys.begin(), keys.end());
  return keys;
}

// Whether `inner` lies in `outer` (inner.level >= outer.level).
bool Contains(const Cube& outer, const Cube& inner, int d) {
  if (inner.level < outer.level) return false;
  const int shift = inner.level - outer.level;
  for (int k = 0; k < d; ++k) {
    if ((inner.pos[k] >> shift) != outer.pos[k]) return false;
  }
  return true;
}

// ---------------------------------------------------------------------------
// Inputs.

struct Input {
  int d;
  GeneratorKind kind;
  int level;
  uint64_t seed;
  // > 0: instead of GenerateCubeMesh, refine each cube with this
  // probability (sparse, deep trees with many unbalanced pairs).
  double sparse = 0;
};

std::string Name(const Input& in) {
  const char* kind = in.kind == GeneratorKind::kRandom  ? "random"
                     : in.kind == GeneratorKind::kPoint ? "point"
                     : in.kind == GeneratorKind::kSphere ? "sphere"
                                                          : "uniform";
  if (in.sparse > 0) kind = "sparse";
  return std::string(kind) + " d=" + std::to_string(in.d) +
         " level=" + std::to_string(in.level) + " seed=" + std::to_string(in.seed);
}

// Small inputs: the reference is quadratic per pass.
std::vector<Input> SmallInputs() {
  std::vector<Input> v;
  for (uint64_t seed : {1, 2, 3, 7}) {
    v.push_back({2, GeneratorKind::kRandom, 6, seed});
    v.push_back({2, GeneratorKind::kPoint, 7, seed});
    v.push_back({3, GeneratorKind::kRandom, 4, seed});
    v.push_back({3, GeneratorKind::kPoint, 5, seed});
    v.push_back({4, GeneratorKind::kRandom, 3, seed});
    v.push_back({4, GeneratorKind::kPoint, 4, seed});
  }
  v.push_back({4, GeneratorKind::kRandom, 3, 11});
  v.push_back({2, GeneratorKind::kSphere, 6, 1});
  v.push_back({3, GeneratorKind::kSphere, 4, 1});
  v.push_back({4, GeneratorKind::kSphere, 3, 1});
  for (uint64_t seed : {5, 6}) {
    v.push_back({2, GeneratorKind::kRandom, 9, seed, 0.45});
    v.push_back({3, GeneratorKind::kRandom, 6, seed, 0.3});
    v.push_back({4, GeneratorKind::kRandom, 5, seed, 0.15});
  }
  return v;
}

CubeMesh Generate(const Input& in) {
  if (in.sparse > 0) {
    absl::StatusOr<CubeMesh> m = RefineWhile(in.d, in.level, [&](const Cube& c) {
      if (c.level == 0) return true;
      const uint64_t h = Mix64(in.seed * 1000003 + MortonEncode(in.d, c.level, c.pos) * 64 + c.level);
      return static_cast<double>(h >> 11) * 0x1p-53 < in.sparse;
    });
    EXPECT_TRUE(m.ok()) << m.status();
    return m.ok() ? *m : CubeMesh{};
  }
  absl::StatusOr<CubeMesh> m = GenerateCubeMesh(in.d, in.kind, in.level, in.seed);
  EXPECT_TRUE(m.ok()) << m.status();
  return m.ok() ? *m : CubeMesh{};
}

// ---------------------------------------------------------------------------

TEST(BalanceReference, ContactDimensionMatchesGeometry) {
  // Pairs of leaves of the same mesh (disjoint interiors).
  for (const Input& in : {Input{2, GeneratorKind::kPoint, 5, 3},
                          Input{3, GeneratorKind::kRandom, 3, 2},
                          Input{4, GeneratorKind::kPoint, 3, 1}}) {
    const CubeMesh m = Generate(in);
    const int scale = MaxLevelOf(m);
    for (const Cube& a : m.cubes) {
      for (const Cube& b : m.cubes) {
        if (a == b) continue;
        ASSERT_EQ(ContactDimension(in.d, a, b),
                  IntersectionDim(in.d, BoxOf(in.d, scale, a), BoxOf(in.d, scale, b)))
            << Name(in) << ": " << CubeToString(in.d, a) << " / "
            << CubeToString(in.d, b);
      }
    }
    for (Connectivity c : kAllConnect) {
      EXPECT_EQ(MinContactDimension(in.d, c), RefMinContact(in.d, c));
    }
  }
}

TEST(BalanceReference, HandCheckedContacts) {
  // 3D, level 2: the cube at (1,1,1) against cubes touching it on a face,
  // an edge, a vertex, and one disjoint from it.
  const Cube c{2, {1, 1, 1}};
  EXPECT_EQ(ContactDimension(3, c, Cube{2, {2, 1, 1}}), 2);
  EXPECT_EQ(ContactDimension(3, c, Cube{2, {2, 2, 1}}), 1);
  EXPECT_EQ(ContactDimension(3, c, Cube{2, {2, 2, 2}}), 0);
  EXPECT_EQ(ContactDimension(3, c, Cube{2, {3, 1, 1}}), -1);
  // Different levels: the level-1 cube at the origin and a level-3 cube
  // touching its upper x face, a level-3 cube on its far edge.
  const Cube big{1, {0, 0, 0}};
  EXPECT_EQ(ContactDimension(3, big, Cube{3, {4, 1, 2}}), 2);
  EXPECT_EQ(ContactDimension(3, big, Cube{3, {4, 4, 2}}), 1);
  EXPECT_EQ(ContactDimension(3, big, Cube{3, {4, 4, 4}}), 0);
  EXPECT_EQ(ContactDimension(3, big, Cube{3, {5, 1, 2}}), -1);
}

TEST(Balance, MatchesMooreGreedyReference) {
  int nontrivial = 0;
  for (const Input& in : SmallInputs()) {
    const CubeMesh m = Generate(in);
    for (Connectivity c : kAllConnect) {
      const CubeMesh got = Balance(m, c);
      const std::vector<Cube> want = RefBalance(in.d, m.cubes, c);
      EXPECT_EQ(got.dim, in.d);
      if (got.cubes.size() > m.cubes.size()) ++nontrivial;
      ASSERT_EQ(Sorted(got.cubes), Sorted(want))
          << Name(in) << " connect=" << ConnectivityName(c) << ": got "
          << got.cubes.size() << " cubes, reference " << want.size();
    }
  }
  // Most inputs are unbalanced, so the comparison is not vacuous.
  EXPECT_GT(nontrivial, 60);
}

TEST(Balance, ResultIsBalancedValidMortonAndRefinesInput) {
  for (const Input& in : SmallInputs()) {
    const CubeMesh m = Generate(in);
    for (Connectivity c : kAllConnect) {
      const CubeMesh b = Balance(m, c);
      const std::string what = Name(in) + " connect=" + std::string(ConnectivityName(c));
      ASSERT_TRUE(ValidateCubeMesh(b).ok()) << what << ": " << ValidateCubeMesh(b);
      EXPECT_TRUE(IsBalanced(b, c)) << what << ": " << *FindUnbalancedPair(b, c);
      EXPECT_FALSE(RefFindUnbalanced(in.d, b.cubes, c).has_value()) << what;
      // Morton order: the anchor-key intervals follow each other.
      const int L = MaxLevelOf(b);
      unsigned __int128 expect = 0;
      for (const Cube& cube : b.cubes) {
        ASSERT_EQ(static_cast<unsigned __int128>(AnchorKey(in.d, L, cube)), expect)
            << what << ": not in Morton order at " << CubeToString(in.d, cube);
        expect += static_cast<unsigned __int128>(1) << (in.d * (L - cube.level));
      }
      // Every output cube lies in an input cube. The input tiles the
      // domain, so look up the ancestors of each output cube.
      std::set<CubeKey> in_set;
      for (const Cube& x : m.cubes) in_set.emplace(x.level, x.pos);
      for (const Cube& cube : b.cubes) {
        bool found = false;
        for (int l = cube.level; l >= 0 && !found; --l) {
          Point p{};
          for (int k = 0; k < in.d; ++k) p[k] = cube.pos[k] >> (cube.level - l);
          if (in_set.count({l, p})) {
            found = true;
            EXPECT_TRUE(Contains(Cube{l, p}, cube, in.d));
          }
        }
        EXPECT_TRUE(found) << what << ": " << CubeToString(in.d, cube)
                           << " lies in no input cube";
      }
      EXPECT_GE(b.cubes.size(), m.cubes.size()) << what;
    }
  }
}

TEST(Balance, BalancedInputIsFixedPoint) {
  for (const Input& in : SmallInputs()) {
    const CubeMesh m = Generate(in);
    for (Connectivity c : kAllConnect) {
      const CubeMesh b = Balance(m, c);
      const CubeMesh bb = Balance(b, c);
      // Balance returns Morton order, so the arrays are equal, not just the
      // sets.
      ASSERT_EQ(bb.cubes, b.cubes) << Name(in) << " connect=" << ConnectivityName(c);
    }
  }
  // A uniform mesh is balanced for everything; Balance returns it unchanged
  // (it is in Morton order already).
  for (int d = 2; d <= 5; ++d) {
    absl::StatusOr<CubeMesh> u = GenerateCubeMesh(d, GeneratorKind::kUniform, 2);
    ASSERT_TRUE(u.ok());
    for (Connectivity c : kAllConnect) {
      EXPECT_TRUE(IsBalanced(*u, c));
      EXPECT_EQ(Balance(*u, c).cubes, u->cubes) << "d=" << d;
    }
  }
  // The root alone.
  for (int d = kMinDim; d <= kMaxDim; ++d) {
    const CubeMesh root{d, {Cube{}}};
    for (Connectivity c : kAllConnect) {
      EXPECT_EQ(Balance(root, c).cubes, root.cubes);
      EXPECT_TRUE(IsBalanced(root, c));
    }
  }
}

TEST(Balance, InputOrderDoesNotMatter) {
  for (const Input& in : SmallInputs()) {
    CubeMesh m = Generate(in);
    const CubeMesh want = Balance(m, Connectivity::kEdge);
    std::reverse(m.cubes.begin(), m.cubes.end());
    // A deterministic shuffle.
    for (size_t i = m.cubes.size(); i > 1; --i) {
      std::swap(m.cubes[i - 1], m.cubes[Mix64(i * 977 + in.seed) % i]);
    }
    EXPECT_EQ(Balance(m, Connectivity::kEdge).cubes, want.cubes) << Name(in);
  }
}

TEST(Balance, StrongerConnectivityImpliesWeaker) {
  for (const Input& in : SmallInputs()) {
    const CubeMesh m = Generate(in);
    const CubeMesh face = Balance(m, Connectivity::kFace);
    const CubeMesh edge = Balance(m, Connectivity::kEdge);
    const CubeMesh vertex = Balance(m, Connectivity::kVertex);
    EXPECT_TRUE(IsBalanced(edge, Connectivity::kFace)) << Name(in);
    EXPECT_TRUE(IsBalanced(vertex, Connectivity::kEdge)) << Name(in);
    EXPECT_TRUE(IsBalanced(vertex, Connectivity::kFace)) << Name(in);
    // Coarsest: a stronger balance never has fewer cubes.
    EXPECT_LE(face.cubes.size(), edge.cubes.size()) << Name(in);
    EXPECT_LE(edge.cubes.size(), vertex.cubes.size()) << Name(in);
    // In 2D an edge is a face.
    if (in.d == 2) {
      EXPECT_EQ(face.cubes, edge.cubes) << Name(in);
    }
  }
}

TEST(Balance, ConnectivitiesDiffer) {
  // 2D: the level-1 cube at (0,0) and a level-3 cube touching it only at
  // its corner (1/2, 1/2). Build that by refining the cube (1,1) twice at
  // its lower-left corner.
  CubeMesh m{2, {Cube{1, {0, 0}}, Cube{1, {1, 0}}, Cube{1, {0, 1}}}};
  m.cubes.push_back(Cube{2, {3, 2}});
  m.cubes.push_back(Cube{2, {2, 3}});
  m.cubes.push_back(Cube{2, {3, 3}});
  for (unsigned j = 0; j < 4; ++j) m.cubes.push_back(ChildCube(2, Cube{2, {2, 2}}, j));
  ASSERT_TRUE(ValidateCubeMesh(m).ok()) << ValidateCubeMesh(m);
  // (1,0) and (0,1) touch the level-3 cube (4,4) on an edge (a face in
  // 2D); (0,0) touches it at a vertex only.
  EXPECT_FALSE(IsBalanced(m, Connectivity::kFace));
  EXPECT_FALSE(IsBalanced(m, Connectivity::kVertex));
  const CubeMesh edge = Balance(m, Connectivity::kEdge);
  const CubeMesh vertex = Balance(m, Connectivity::kVertex);
  // Edge: split (1,0) and (0,1): 1 + 4 + 4 + 3 + 4 = 16 cubes.
  EXPECT_EQ(edge.cubes.size(), 16u);
  // Vertex: also split (0,0): 19 cubes.
  EXPECT_EQ(vertex.cubes.size(), 19u);

  // 3D: a level-1 cube touching a level-3 region along an edge only is
  // unbalanced for edges but not for faces.
  CubeMesh e;
  e.dim = 3;
  for (unsigned j = 0; j < 8; ++j) {
    const Cube c = ChildCube(3, Cube{}, j);
    if (j != 3) {  // j = 3: the cube at (1,1,0)
      e.cubes.push_back(c);
      continue;
    }
    // Refine (1,1,0) into level 2, and its child at the lower x, lower y
    // corner (the one on the edge x = y = 1/2 shared with (0,0,0)) again.
    for (unsigned i = 0; i < 8; ++i) {
      const Cube g = ChildCube(3, c, i);
      if ((i & 3u) != 0) {
        e.cubes.push_back(g);
      } else {
        for (unsigned h = 0; h < 8; ++h) e.cubes.push_back(ChildCube(3, g, h));
      }
    }
  }
  ASSERT_TRUE(ValidateCubeMesh(e).ok()) << ValidateCubeMesh(e);
  // The level-3 cubes at x, y in [1/2, 5/8], z in [0, 1/2] touch the
  // level-1 cubes (0,1,0), (1,0,0) and (1,1,1) on faces, (0,0,0), (0,1,1)
  // and (1,0,1) on edges only, and (0,0,1) at a vertex.
  const CubeMesh ef = Balance(e, Connectivity::kFace);
  const CubeMesh ee = Balance(e, Connectivity::kEdge);
  EXPECT_EQ(Sorted(ef.cubes), Sorted(RefBalance(3, e.cubes, Connectivity::kFace)));
  EXPECT_EQ(Sorted(ee.cubes), Sorted(RefBalance(3, e.cubes, Connectivity::kEdge)));
  // 7 level-1 + 6 level-2 + 16 level-3 cubes; each split adds 7.
  ASSERT_EQ(e.cubes.size(), 29u);
  EXPECT_EQ(ef.cubes.size(), 29u + 3 * 7);
  EXPECT_EQ(ee.cubes.size(), 29u + 6 * 7);
  EXPECT_EQ(Balance(e, Connectivity::kVertex).cubes.size(), 29u + 7 * 7);
  EXPECT_TRUE(IsBalanced(e, Connectivity::kFace) == false);
  EXPECT_TRUE(IsBalanced(ef, Connectivity::kFace));
  EXPECT_FALSE(IsBalanced(ef, Connectivity::kEdge));
}

// One Balancer over a sequence of meshes of changing dimension, depth and
// size (larger, then smaller: its kept working sets and the reused output
// hold stale data) gives what Balance gives for each.
TEST(Balancer, ReusedOverChangingMeshesMatchesBalance) {
  struct Input {
    int d;
    GeneratorKind kind;
    int level;
    uint64_t seed;
    Connectivity connect;
  };
  const Input inputs[] = {
      {3, GeneratorKind::kSphere, 6, 0, Connectivity::kEdge},
      {3, GeneratorKind::kPoint, 8, 0, Connectivity::kVertex},
      {2, GeneratorKind::kRandom, 7, 11, Connectivity::kFace},
      {4, GeneratorKind::kRandom, 4, 12, Connectivity::kEdge},
      {3, GeneratorKind::kUniform, 0, 0, Connectivity::kEdge},  // one cube
      {2, GeneratorKind::kPoint, 12, 0, Connectivity::kEdge},
      {3, GeneratorKind::kRandom, 5, 13, Connectivity::kEdge},
  };
  Balancer balancer;
  CubeMesh out;
  for (const Input& in : inputs) {
    absl::StatusOr<CubeMesh> m = GenerateCubeMesh(in.d, in.kind, in.level, in.seed);
    ASSERT_TRUE(m.ok()) << m.status();
    balancer.Run(*m, in.connect, out);
    const CubeMesh expected = Balance(*m, in.connect);
    EXPECT_EQ(out.dim, expected.dim);
    ASSERT_EQ(out.cubes.size(), expected.cubes.size()) << "d=" << in.d << " level=" << in.level;
    EXPECT_TRUE(out.cubes == expected.cubes) << "d=" << in.d << " level=" << in.level;
    EXPECT_TRUE(IsBalanced(out, in.connect));
  }
}

TEST(FindUnbalancedPair, AgreesWithReference) {
  int unbalanced_seen = 0, balanced_seen = 0;
  for (const Input& in : SmallInputs()) {
    const CubeMesh m = Generate(in);
    for (Connectivity c : kAllConnect) {
      const std::string what = Name(in) + " connect=" + std::string(ConnectivityName(c));
      const std::optional<std::string> got = FindUnbalancedPair(m, c);
      const bool ref = RefFindUnbalanced(in.d, m.cubes, c).has_value();
      ASSERT_EQ(got.has_value(), ref) << what;
      if (got) {
        ++unbalanced_seen;
        EXPECT_NE(got->find(std::string(ConnectivityName(c))), std::string::npos) << *got;
        EXPECT_NE(got->find("cube level"), std::string::npos) << *got;
        EXPECT_FALSE(IsBalanced(m, c));
      }
      // And on the balanced result.
      const CubeMesh b = Balance(m, c);
      EXPECT_FALSE(FindUnbalancedPair(b, c).has_value()) << what;
      ++balanced_seen;
    }
  }
  EXPECT_GT(unbalanced_seen, 20);
  EXPECT_GT(balanced_seen, 20);
}

TEST(FindUnbalancedPair, NamesANeighbouringPairTwoLevelsApart) {
  // The message names the coarse cube and a fine one; parse them back and
  // check they are neighbours two or more levels apart.
  for (const Input& in : SmallInputs()) {
    const CubeMesh m = Generate(in);
    for (Connectivity c : kAllConnect) {
      const std::optional<std::string> msg = FindUnbalancedPair(m, c);
      if (!msg) continue;
      // Find the named cubes by their string form.
      const Cube* coarse = nullptr;
      const Cube* fine = nullptr;
      for (const Cube& x : m.cubes) {
        const std::string s = "cube " + CubeToString(in.d, x);
        const size_t at = msg->find(s);
        if (at == std::string::npos) continue;
        // Make sure the match is not a prefix of a longer position.
        const size_t end = at + s.size();
        if (end < msg->size() && (*msg)[end] >= '0' && (*msg)[end] <= '9') continue;
        if (at == 0) {
          coarse = &x;
        } else {
          fine = &x;
        }
      }
      ASSERT_NE(coarse, nullptr) << *msg;
      ASSERT_NE(fine, nullptr) << *msg;
      EXPECT_GE(fine->level, coarse->level + 2) << *msg;
      const int L = MaxLevelOf(m);
      EXPECT_GE(IntersectionDim(in.d, BoxOf(in.d, L, *coarse), BoxOf(in.d, L, *fine)),
                RefMinContact(in.d, c))
          << *msg;
    }
  }
}

TEST(Connectivity, NamesRoundTrip) {
  for (Connectivity c : kAllConnect) {
    EXPECT_EQ(ParseConnectivity(ConnectivityName(c)), c);
  }
  EXPECT_FALSE(ParseConnectivity("corner").has_value());
  EXPECT_FALSE(ParseConnectivity("").has_value());
}

// A limit stops the balancer before it builds the output: at the exact
// size it builds; one below, it returns a count above the limit that the
// result has at least, and leaves the output empty.
TEST(Balancer, StopsOnceTheResultIsOverTheLimit) {
  for (int d = 2; d <= 4; ++d) {
    for (uint64_t seed : {3, 8}) {
      absl::StatusOr<CubeMesh> m = GenerateCubeMesh(d, GeneratorKind::kRandom, 12 / d + 1, seed);
      ASSERT_TRUE(m.ok()) << m.status();
      for (Connectivity c : {Connectivity::kFace, Connectivity::kEdge, Connectivity::kVertex}) {
        const uint64_t n = Balance(*m, c).cubes.size();
        ASSERT_GT(n, 1u);
        Balancer balancer;
        CubeMesh out;
        CountEstimate made = balancer.Run(*m, c, out, n);
        EXPECT_EQ(made.kind, CountEstimate::kExact);
        EXPECT_EQ(made.count, n);
        EXPECT_EQ(out.cubes.size(), n);
        for (uint64_t limit : {n - 1, n / 2, uint64_t{1}}) {
          made = balancer.Run(*m, c, out, limit);
          EXPECT_EQ(made.kind, CountEstimate::kAtLeast) << "d=" << d << " limit=" << limit;
          EXPECT_GT(made.count, limit);
          EXPECT_LE(made.count, n);
          EXPECT_TRUE(out.cubes.empty());
        }
      }
    }
  }
}

// The balanced mesh does not depend on the input's order.
TEST(Balance, ShuffledInputGivesTheSameMesh) {
  for (int d = 2; d <= 4; ++d) {
    absl::StatusOr<CubeMesh> m = GenerateCubeMesh(d, GeneratorKind::kSphere, 12 / d + 1, 1);
    ASSERT_TRUE(m.ok()) << m.status();
    CubeMesh shuffled = *m;
    std::mt19937_64 rng(d);
    std::shuffle(shuffled.cubes.begin(), shuffled.cubes.end(), rng);
    EXPECT_TRUE(Balance(shuffled, Connectivity::kEdge).cubes ==
                Balance(*m, Connectivity::kEdge).cubes) << d;
  }
}

}  // namespace
}  // namespace diamesh
