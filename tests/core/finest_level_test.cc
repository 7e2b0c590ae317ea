// Meshes at the finest level each dimension supports (MaxLevel(d) cubes,
// MaxGridLevel(d) vertex grid), offline: a CubeTree refined through its
// incremental deltas (as diameshd applies them) and a DiamondHierarchy,
// refined at the domain's corners and centre down to the finest level,
// stay conforming and cover exactly the unit cube. One level more is
// refused. (The same through the server: mesh_service_test.cc.)
#include <gtest/gtest.h>

#include <map>
#include <vector>

#include "core/bisection/triangulate.h"
#include "core/cubes/cube_tree.h"
#include "core/encoding/cube_parts.h"
#include "core/encoding/diamond_encoding.h"
#include "core/hierarchy/diamond_hierarchy.h"
#include "core/validate/validate.h"

namespace diamesh {
namespace {

// The refinement targets, as unit coordinates (1.0 is the upper side). In
// d <= 4 the 2^d corners of the domain and its centre. In d >= 5 the
// edge-balance ripple makes that too big for a test (in 6D the centre alone
// gives 24,256 cubes and 230M simplices), so the corners 0...0 and 1...1 in
// 5D, which still reach both ends of every coordinate's range, and in 6D
// the corner 1...1 alone (505 cubes, 4.9M simplices), the top of the range
// where an overflow would show.
std::vector<std::array<double, kMaxDim>> Targets(int d) {
  std::vector<std::array<double, kMaxDim>> out;
  for (unsigned j = 0; j < (1u << d); ++j) {
    const unsigned all = (1u << d) - 1;
    if ((d == 5 && j != 0 && j != all) || (d == 6 && j != all)) continue;
    std::array<double, kMaxDim> x{};
    for (int k = 0; k < d; ++k) x[k] = (j >> k) & 1u ? 1.0 : 0.0;
    out.push_back(x);
  }
  if (d <= 4) {
    std::array<double, kMaxDim> centre{};
    for (int k = 0; k < d; ++k) centre[k] = 0.5;
    out.push_back(centre);
  }
  return out;
}

using MaskMap = std::map<uint64_t, std::vector<uint8_t>>;

DiamondRecords RecordsOf(int d, int grid, const MaskMap& masks) {
  DiamondRecords r;
  r.dim = d;
  r.grid = grid;
  for (const auto& [key, m] : masks) {
    r.keys.push_back(key);
    r.masks.insert(r.masks.end(), m.begin(), m.end());
  }
  return r;
}

class FinestLevel : public ::testing::TestWithParam<int> {};

TEST_P(FinestLevel, CubeTreeBeyondTheLimitIsRefused) {
  const int d = GetParam();
  const CubeMesh root{d, {Cube{}}};
  absl::StatusOr<CubeTree> t = CubeTree::Create(root, MaxLevel(d) + 1);
  ASSERT_EQ(t.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(t.status().message().find(absl::StrCat(MaxLevel(d))), std::string_view::npos)
      << t.status();
}

TEST_P(FinestLevel, DiamondHierarchyBeyondTheLimitIsRefused) {
  const int d = GetParam();
  absl::StatusOr<DiamondHierarchy> h = DiamondHierarchy::Create(d, MaxGridLevel(d) + 1);
  ASSERT_EQ(h.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(h.status().message().find(absl::StrCat(MaxGridLevel(d))), std::string_view::npos)
      << h.status();
}

// Splits at each target down to MaxLevel(d), applying each split's parts
// delta to the records as diameshd does; the records stay the encoding of
// the whole triangulation, which is conforming and of volume 1.
TEST_P(FinestLevel, CubeTreeDeltasAtTheFinestLevel) {
  const int d = GetParam();
  const int L = MaxLevel(d);
  CubeTree tree = *CubeTree::Create(CubeMesh{d, {Cube{}}}, L);
  TriangulateOptions opt;
  opt.grid = tree.grid();
  opt.validate = false;
  MaskMap masks;
  {
    const DiamondRecords start = *EncodeSimplices(*Triangulate(tree.ToMesh(), opt));
    for (size_t r = 0; r < start.size(); ++r) {
      masks[start.keys[r]] = std::vector<uint8_t>(start.mask(r), start.mask(r) + MaskBytes(d));
    }
  }
  const int64_t side = int64_t{1} << L;
  for (const auto& x : Targets(d)) {
    Point cell{};
    for (int k = 0; k < d; ++k) {
      cell[k] = static_cast<uint32_t>(std::min<int64_t>(side - 1, static_cast<int64_t>(x[k] * side)));
    }
    for (;;) {
      const Cube leaf = tree.Locate(cell);
      if (leaf.level >= L) break;
      absl::StatusOr<CubeTree::Change> ch = tree.Split(leaf);
      ASSERT_TRUE(ch.ok()) << ch.status();
      const PartsDelta delta = CubePartsDelta(tree, *ch);
      for (const DiamondPart& p : delta.removed) {
        auto it = masks.find(p.key);
        ASSERT_TRUE(it != masks.end() && (it->second[p.bit >> 3] >> (p.bit & 7) & 1u))
            << "d=" << d << " level " << leaf.level << ": removing an absent part";
        it->second[p.bit >> 3] &= static_cast<uint8_t>(~(1u << (p.bit & 7)));
        if (std::all_of(it->second.begin(), it->second.end(), [](uint8_t b) { return b == 0; })) {
          masks.erase(it);
        }
      }
      for (const DiamondPart& p : delta.added) {
        auto& m = masks[p.key];
        m.resize(MaskBytes(d));
        ASSERT_FALSE(m[p.bit >> 3] >> (p.bit & 7) & 1u)
            << "d=" << d << " level " << leaf.level << ": adding a present part";
        m[p.bit >> 3] |= static_cast<uint8_t>(1u << (p.bit & 7));
      }
    }
  }
  const CubeMesh cubes = tree.ToMesh();
  ASSERT_EQ(MaxLevelOf(cubes), L);
  const DiamondRecords full = *EncodeSimplices(*Triangulate(cubes, opt));
  const DiamondRecords tracked = RecordsOf(d, tree.grid(), masks);
  ASSERT_EQ(tracked.keys, full.keys) << "d=" << d;
  ASSERT_EQ(tracked.masks, full.masks) << "d=" << d;
  const SimplexMesh mesh = DecodeToMesh(tracked);
  EXPECT_TRUE(CheckConforming(mesh).ok()) << CheckConforming(mesh);
  EXPECT_TRUE(CheckVolume(mesh).ok()) << CheckVolume(mesh);
}

// Refines the diamond holding each target until it is a finest diamond.
TEST_P(FinestLevel, DiamondHierarchyAtTheFinestGrid) {
  const int d = GetParam();
  const int N = MaxGridLevel(d);
  DiamondHierarchy h = *DiamondHierarchy::Create(d, N);
  int deepest = 0;
  for (const auto& x : Targets(d)) {
    for (;;) {
      const Point c = h.LocateLeaf(x);
      const Diamond dm = *Diamond::FromCentre(d, N, c);
      deepest = std::max(deepest, dm.cube_level());
      if (dm.cls() == d - 1 && dm.scale() == 0) break;  // finest: no children
      absl::StatusOr<std::vector<Point>> done = h.Refine(c);
      ASSERT_TRUE(done.ok()) << done.status();
      ASSERT_FALSE(done->empty());
    }
  }
  EXPECT_EQ(deepest, N - 1);
  const DiamondRecords rec = h.Encode();
  ASSERT_TRUE(ValidateRecords(rec).ok()) << ValidateRecords(rec);
  const SimplexMesh mesh = DecodeToMesh(rec);
  EXPECT_TRUE(CheckConforming(mesh).ok()) << CheckConforming(mesh);
  EXPECT_TRUE(CheckVolume(mesh).ok()) << CheckVolume(mesh);
}

INSTANTIATE_TEST_SUITE_P(Dims, FinestLevel, ::testing::Range(kMinDim, kMaxDim + 1),
                         [](const auto& info) { return absl::StrCat("d", info.param); });

}  // namespace
}  // namespace diamesh
