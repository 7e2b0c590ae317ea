#include "core/hierarchy/diamond_hierarchy.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

#include "absl/strings/str_cat.h"
#include "core/grid/grid_bits.h"
#include "core/validate/validate.h"

namespace diamesh {
namespace {

// All ancestors of c (parents, their parents, ...), by breadth-first search.
std::set<uint64_t> Ancestors(int d, int grid, const Point& c) {
  std::set<uint64_t> seen;
  std::vector<Point> todo{c};
  while (!todo.empty()) {
    const Point p = todo.back();
    todo.pop_back();
    for (const Point& q : Diamond::FromCentre(d, grid, p)->Parents()) {
      if (seen.insert(PackPoint(d, q)).second) todo.push_back(q);
    }
  }
  return seen;
}

Point RandomRefinableCentre(int d, int grid, std::mt19937_64& rng) {
  for (;;) {
    Point c{};
    for (int k = 0; k < d; ++k) c[k] = static_cast<uint32_t>(rng() % ((1u << grid) + 1));
    const auto dm = Diamond::FromCentre(d, grid, c);
    if (dm && !(dm->cls() == d - 1 && dm->scale() == 0)) return c;
  }
}

void ExpectConformingMesh(const DiamondHierarchy& h) {
  const DiamondRecords records = h.Encode();
  for (size_t r = 0; r < records.size(); ++r) {
    ASSERT_EQ(h.MaskOf(CentreOfKey(h.dim(), records.keys[r])),
              MaskFromBytes(h.dim(), records.mask(r)));
  }
  ASSERT_TRUE(ValidateRecords(records).ok()) << ValidateRecords(records);
  const SimplexMesh mesh = DecodeToMesh(records);
  ASSERT_TRUE(CheckConforming(mesh).ok()) << CheckConforming(mesh);
  ASSERT_TRUE(CheckVolume(mesh).ok()) << CheckVolume(mesh);
  EXPECT_LE(CountShapeClasses(mesh), h.dim());
  EXPECT_EQ(static_cast<int64_t>(records.size()), CountDiamonds(mesh));
}

class HierarchyDims : public ::testing::TestWithParam<int> {};

TEST_P(HierarchyDims, RandomRefineAndCoarsenStayConforming) {
  const int d = GetParam();
  const int grid = d == 2 ? 5 : (d == 3 ? 3 : 2);
  DiamondHierarchy h = *DiamondHierarchy::Create(d, grid);
  std::mt19937_64 rng(1234 + d);
  ExpectConformingMesh(h);
  for (int step = 0; step < 40; ++step) {
    if (rng() % 3 != 0 || h.num_refined() == 0) {
      ASSERT_TRUE(h.Refine(RandomRefinableCentre(d, grid, rng)).ok());
    } else {
      // Coarsen a refined diamond with no refined child, if we pick one.
      std::vector<Point> refined = h.RefinedCentres();
      const Point c = refined[rng() % refined.size()];
      const absl::Status st = h.Coarsen(c);
      bool has_refined_child = false;
      for (const Point& ch : Diamond::FromCentre(d, grid, c)->Children()) {
        has_refined_child = has_refined_child || h.IsRefined(ch);
      }
      EXPECT_EQ(st.ok(), !has_refined_child) << st;
    }
    ExpectConformingMesh(h);
  }
}

TEST_P(HierarchyDims, ClosureIsMinimal) {
  const int d = GetParam();
  const int grid = d == 2 ? 5 : 3;
  DiamondHierarchy h = *DiamondHierarchy::Create(d, grid);
  std::mt19937_64 rng(99 + d);
  for (int step = 0; step < 15; ++step) {
    const Point c = RandomRefinableCentre(d, grid, rng);
    std::set<uint64_t> expect;
    if (!h.IsRefined(c)) {
      expect.insert(PackPoint(d, c));
      for (uint64_t a : Ancestors(d, grid, c)) {
        if (!h.IsRefined(UnpackPoint(d, a))) expect.insert(a);
      }
    }
    const std::vector<Point> done = *h.Refine(c);
    std::set<uint64_t> got;
    for (const Point& p : done) got.insert(PackPoint(d, p));
    EXPECT_EQ(got, expect);
    EXPECT_EQ(got.size(), done.size());
    // Every refined diamond has its parents refined.
    for (const Point& p : h.RefinedCentres()) {
      for (const Point& q : Diamond::FromCentre(d, grid, p)->Parents()) EXPECT_TRUE(h.IsRefined(q));
    }
  }
}

TEST_P(HierarchyDims, RecordsRoundTrip) {
  const int d = GetParam();
  const int grid = d == 2 ? 5 : 3;
  DiamondHierarchy h = *DiamondHierarchy::Create(d, grid);
  std::mt19937_64 rng(7 + d);
  for (int step = 0; step < 10; ++step) ASSERT_TRUE(h.Refine(RandomRefinableCentre(d, grid, rng)).ok());
  const DiamondRecords records = h.Encode();
  absl::StatusOr<DiamondHierarchy> back = DiamondHierarchy::FromRecords(records);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->Encode().keys, records.keys);
  EXPECT_EQ(back->Encode().masks, records.masks);
  // Minimal: refined diamonds that the mesh does not need are not kept.
  EXPECT_LE(back->num_refined(), h.num_refined());
}

TEST_P(HierarchyDims, LocateAndRefineToDepth) {
  const int d = GetParam();
  const int grid = d == 2 ? 6 : 3;
  DiamondHierarchy h = *DiamondHierarchy::Create(d, grid);
  std::array<double, kMaxDim> x{};
  for (int k = 0; k < d; ++k) x[k] = 0.31 + 0.07 * k;
  const int depth = d * (grid - 1);
  for (;;) {
    const Point c = h.LocateLeaf(x);
    const Diamond dm = *Diamond::FromCentre(d, grid, c);
    if (DiamondHierarchy::Depth(dm) >= depth) break;
    ASSERT_TRUE(h.Refine(c).ok());
  }
  ExpectConformingMesh(h);
  EXPECT_GT(h.num_refined(), static_cast<size_t>(depth));
}

INSTANTIATE_TEST_SUITE_P(D, HierarchyDims, ::testing::Values(2, 3, 4));

// FromRefined checks closure with a bitmap of the grid when the set is
// dense in it and with hash probes when it is sparse: the small grid takes
// the first path, the large one the second.
TEST_P(HierarchyDims, FromRefinedRebuildsTheHierarchy) {
  const int d = GetParam();
  for (const int grid : {d == 2 ? 5 : 3, d == 2 ? 14 : 7}) {
    SCOPED_TRACE(absl::StrCat("grid ", grid));
    DiamondHierarchy h = *DiamondHierarchy::Create(d, grid);
    std::mt19937_64 rng(31 + d);
    for (int step = 0; step < 12; ++step) ASSERT_TRUE(h.Refine(RandomRefinableCentre(d, grid, rng)).ok());
    std::vector<Point> refined = h.RefinedCentres();
    std::shuffle(refined.begin(), refined.end(), rng);
    refined.push_back(refined.front());  // a repeat
    const bool small = grid <= 5;
    EXPECT_EQ(GridBits::PointCount(d, grid) <= 64 * h.num_refined(), small)
        << "the test no longer takes both closure-check paths";
    absl::StatusOr<DiamondHierarchy> back = DiamondHierarchy::FromRefined(d, grid, refined);
    ASSERT_TRUE(back.ok()) << back.status();
    EXPECT_EQ(back->num_refined(), h.num_refined());
    EXPECT_EQ(back->Encode().keys, h.Encode().keys);
    EXPECT_EQ(back->Encode().masks, h.Encode().masks);
    // back holds the sorted form until its first edit: the queries agree
    // with h's hash form before, and the edits after.
    ExpectConformingMesh(*back);
    for (int probe = 0; probe < 200; ++probe) {
      const Point c = RandomRefinableCentre(d, grid, rng);
      ASSERT_EQ(back->IsRefined(c), h.IsRefined(c)) << PackPoint(d, c);
    }
    std::array<double, kMaxDim> x{};
    for (int k = 0; k < d; ++k) x[k] = 0.37 + 0.05 * k;
    EXPECT_EQ(back->LocateLeaf(x), h.LocateLeaf(x));
    std::vector<Point> centres = back->RefinedCentres();
    EXPECT_EQ(centres.size(), h.num_refined());
    for (const Point& c : centres) ASSERT_TRUE(h.IsRefined(c)) << PackPoint(d, c);
    const Point more = RandomRefinableCentre(d, grid, rng);
    ASSERT_TRUE(back->Refine(more).ok());
    ASSERT_TRUE(h.Refine(more).ok());
    EXPECT_EQ(back->Encode().keys, h.Encode().keys);
    EXPECT_EQ(back->Encode().masks, h.Encode().masks);
    // Without the root, nothing else is closed.
    std::vector<Point> open;
    for (const Point& c : refined) {
      if (c != h.Root()) open.push_back(c);
    }
    ASSERT_FALSE(open.empty());
    absl::StatusOr<DiamondHierarchy> bad = DiamondHierarchy::FromRefined(d, grid, open);
    ASSERT_FALSE(bad.ok());
    EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(bad.status().message().find("not closed"), std::string::npos) << bad.status();
  }
}

// Encode radix-sorts (child, parent) pairs; past 2^15 of them and 22 key
// bits (grid 7 in 3D) the sort hands them over in several runs, which the
// small hierarchies above never reach.
TEST(Hierarchy, EncodeOfALargeHierarchy) {
  const int d = 3, grid = 7;
  DiamondHierarchy h = *DiamondHierarchy::Create(d, grid);
  std::mt19937_64 rng(5);
  // Everything down to depth 12 (the cubes of level 4), deeper at random.
  std::vector<Point> todo{h.Root()};
  while (!todo.empty()) {
    const Point c = todo.back();
    todo.pop_back();
    const Diamond dm = *Diamond::FromCentre(d, grid, c);
    if (h.IsRefined(c) || (dm.cls() == d - 1 && dm.scale() == 0)) continue;
    if (DiamondHierarchy::Depth(dm) > 12 && rng() % 64 != 0) continue;
    const absl::StatusOr<std::vector<Point>> done = h.Refine(c);
    ASSERT_TRUE(done.ok()) << done.status();
    for (const Point& p : *done) {
      for (const Point& child : Diamond::FromCentre(d, grid, p)->Children()) todo.push_back(child);
    }
  }
  size_t pairs = 0;
  for (const Point& c : h.RefinedCentres()) pairs += Diamond::FromCentre(d, grid, c)->Children().size();
  ASSERT_GT(pairs, size_t{1} << 15) << pairs;
  ExpectConformingMesh(h);
}

// On the finest grids a centre key leaves no room for the parent slot
// beside it, and Encode sorts (key, slot) pairs in their wide form.
TEST(Hierarchy, EncodeOnTheLargestGrid) {
  for (int d = 2; d <= 4; ++d) {
    const int grid = MaxGridLevel(d);
    SCOPED_TRACE(absl::StrCat("d=", d, " grid=", grid));
    ASSERT_GT(d * (grid + 1) + 4, 64);
    DiamondHierarchy h = *DiamondHierarchy::Create(d, grid);
    std::array<double, kMaxDim> x{};
    for (int k = 0; k < d; ++k) x[k] = 0.23 + 0.11 * k;
    for (int depth = 0; depth < 4 * d;) {
      const Point c = h.LocateLeaf(x);
      depth = DiamondHierarchy::Depth(*Diamond::FromCentre(d, grid, c));
      ASSERT_TRUE(h.Refine(c).ok());
    }
    ExpectConformingMesh(h);
  }
}

TEST(Hierarchy, FromRefinedRejectsPointsThatAreNoRefinableCentre) {
  for (const Point& p : {Point{0, 0, 0}, Point{9, 1, 1}, Point{1, 0, 0}}) {
    absl::StatusOr<DiamondHierarchy> h = DiamondHierarchy::FromRefined(3, 3, {Point{4, 4, 4}, p});
    ASSERT_FALSE(h.ok());
    EXPECT_EQ(h.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(h.status().message().find("refinable diamond"), std::string::npos) << h.status();
  }
  EXPECT_TRUE(DiamondHierarchy::FromRefined(3, 3, {}).ok());
}

TEST(Hierarchy, RejectsBadRequests) {
  DiamondHierarchy h = *DiamondHierarchy::Create(3, 3);
  EXPECT_FALSE(h.Refine(Point{0, 0, 0}).ok());    // a domain corner
  EXPECT_FALSE(h.Refine(Point{9, 1, 1}).ok());    // outside
  EXPECT_FALSE(h.Refine(Point{1, 0, 0}).ok());    // finest class-2 diamond
  EXPECT_FALSE(h.Coarsen(Point{4, 4, 4}).ok());   // not refined
  ASSERT_TRUE(h.Refine(Point{4, 4, 4}).ok());
  ASSERT_TRUE(h.Refine(Point{4, 4, 0}).ok());
  EXPECT_FALSE(h.Coarsen(Point{4, 4, 4}).ok());   // child refined
  EXPECT_FALSE(DiamondHierarchy::Create(7, 3).ok());
  EXPECT_FALSE(DiamondHierarchy::Create(3, 25).ok());
}

TEST(Hierarchy, TriangulationRecordsAreNotADiamondMesh) {
  // A Sigma_h mesh refines the root diamond of a cube only partly... here:
  // a hierarchy with the root refined has 2d facet diamonds whole.
  DiamondHierarchy h = *DiamondHierarchy::Create(2, 2);
  ASSERT_TRUE(h.Refine(Point{2, 2}).ok());
  DiamondRecords r = h.Encode();
  // Remove one part of one record: no hierarchy gives that mesh.
  r.masks[0] &= static_cast<uint8_t>(r.masks[0] - 1);
  if (r.masks[0] != 0) {
    EXPECT_FALSE(DiamondHierarchy::FromRecords(r).ok());
  }
}

}  // namespace
}  // namespace diamesh
