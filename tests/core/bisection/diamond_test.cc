// Property tests for core/bisection/diamond.h, over every central vertex of a small
// vertex grid: addressing (scale, class, spine), the counts and the
// geometry of the simplices (they tile the diamond's domain), the
// parent/child relation, and that refining a diamond bisects its simplices
// into exactly the simplices its children get from it.
#include "core/bisection/diamond.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/grid/simplex_mesh.h"
#include "core/validate/validate.h"

namespace diamesh {
namespace {

std::string PointToString(int d, const Point& p) {
  return absl::StrCat("(", absl::StrJoin(p.begin(), p.begin() + d, " "), ")");
}

// Every point of [0, 2^grid]^d.
std::vector<Point> AllGridPoints(int d, int grid) {
  const uint32_t n = (1u << grid) + 1;
  std::vector<Point> out;
  Point p{};
  for (;;) {
    out.push_back(p);
    int k = 0;
    while (k < d && ++p[k] == n) p[k++] = 0;
    if (k == d) break;
  }
  return out;
}

bool IsDomainCorner(int d, int grid, const Point& p) {
  for (int k = 0; k < d; ++k) {
    if (p[k] != 0 && p[k] != (1u << grid)) return false;
  }
  return true;
}

bool InDomain(int d, int grid, const Point& p) {
  for (int k = 0; k < d; ++k) {
    if (p[k] > (1u << grid)) return false;
  }
  return true;
}

// A simplex as its sorted packed vertices; unused entries are ~0 and sort
// last.
using Key = std::array<uint64_t, kMaxDim + 1>;
constexpr uint64_t kPad = ~uint64_t{0};
Key KeyOf(int d, const SimplexPoints& s) {
  Key k;
  k.fill(kPad);
  for (int v = 0; v <= d; ++v) k[v] = PackPoint(d, s[v]);
  std::sort(k.begin(), k.end());
  return k;
}

// A SimplexMesh of a list of simplices, for ScaledVolume.
SimplexMesh MeshOf(int d, int grid, const std::vector<SimplexPoints>& simplices) {
  SimplexMesh m;
  m.dim = d;
  m.grid = grid;
  std::map<uint64_t, uint32_t> index;
  for (const SimplexPoints& s : simplices) {
    for (int v = 0; v <= d; ++v) {
      const uint64_t key = PackPoint(d, s[v]);
      auto [it, inserted] = index.try_emplace(key, static_cast<uint32_t>(index.size()));
      if (inserted) {
        for (int k = 0; k < d; ++k) m.coords.push_back(s[v][k]);
      }
      m.simplices.push_back(it->second);
    }
  }
  return m;
}

int RefTrailingZeros(uint32_t v, int grid) {
  if (v == 0) return grid;
  int z = 0;
  while (!((v >> z) & 1u)) ++z;
  return z;
}

struct GridCase {
  int d;
  int grid;
};
const GridCase kCases[] = {{2, 3}, {3, 3}, {4, 2}, {5, 2}};

class DiamondGrid : public ::testing::TestWithParam<GridCase> {
 protected:
  // Every diamond of the grid, by packed central vertex.
  std::map<uint64_t, Diamond> AllDiamonds() const {
    const auto [d, grid] = GetParam();
    std::map<uint64_t, Diamond> out;
    for (const Point& c : AllGridPoints(d, grid)) {
      std::optional<Diamond> dm = Diamond::FromCentre(d, grid, c);
      if (IsDomainCorner(d, grid, c)) {
        EXPECT_FALSE(dm.has_value()) << PointToString(d, c);
        continue;
      }
      EXPECT_TRUE(dm.has_value()) << PointToString(d, c);
      if (dm) out.emplace(PackPoint(d, c), *dm);
    }
    EXPECT_EQ(out.size(), AllGridPoints(d, grid).size() - (size_t{1} << d));
    return out;
  }
};

TEST_P(DiamondGrid, ScaleClassAndSpine) {
  const auto [d, grid] = GetParam();
  int per_class[kMaxDim] = {};
  for (const auto& [key, dm] : AllDiamonds()) {
    const Point& c = dm.centre();
    const std::string what = PointToString(d, c);
    EXPECT_EQ(dm.dim(), d);
    EXPECT_EQ(dm.grid(), grid);
    int s = grid;
    for (int k = 0; k < d; ++k) s = std::min(s, RefTrailingZeros(c[k], grid));
    ASSERT_EQ(dm.scale(), s) << what;
    int odd = 0;
    unsigned odd_mask = 0;
    for (int k = 0; k < d; ++k) {
      if ((c[k] >> s) & 1u) {
        ++odd;
        odd_mask |= 1u << k;
      }
    }
    ASSERT_EQ(dm.cls(), d - odd) << what;
    ASSERT_GE(dm.cls(), 0);
    ASSERT_LT(dm.cls(), d);
    EXPECT_EQ(dm.odd_axes(), odd_mask) << what;
    EXPECT_EQ(dm.cube_level(), grid - s - 1) << what;
    ++per_class[dm.cls()];

    // The spine: the diagonal of the (d-i)-cube of side 2^(s+1) around c
    // in the odd axes, through c.
    const auto [a, b] = dm.Spine();
    const uint32_t h = 1u << s;
    for (int k = 0; k < d; ++k) {
      if ((odd_mask >> k) & 1u) {
        EXPECT_EQ(std::abs(int64_t{a[k]} - int64_t{c[k]}), h) << what;
        EXPECT_EQ(int64_t{a[k]} + int64_t{b[k]}, 2 * int64_t{c[k]}) << what;
      } else {
        EXPECT_EQ(a[k], c[k]) << what;
        EXPECT_EQ(b[k], c[k]) << what;
      }
    }
    EXPECT_TRUE(InDomain(d, grid, a) && InDomain(d, grid, b)) << what;
    // Both endpoints have one residue mod 2^(s+2) on all odd axes.
    const uint32_t mod = 4u << s;
    int first = -1;
    for (int k = 0; k < d; ++k) {
      if (!((odd_mask >> k) & 1u)) continue;
      if (first < 0) {
        first = k;
        continue;
      }
      EXPECT_EQ(a[k] % mod, a[first] % mod) << what;
      EXPECT_EQ(b[k] % mod, b[first] % mod) << what;
    }
  }
  // Every class occurs.
  for (int i = 0; i < d; ++i) EXPECT_GT(per_class[i], 0) << "class " << i;
}

TEST_P(DiamondGrid, FromCentreRejects) {
  const auto [d, grid] = GetParam();
  Point c{};
  for (int k = 0; k < d; ++k) c[k] = 1;
  EXPECT_TRUE(Diamond::FromCentre(d, grid, c).has_value());
  Point out = c;
  out[d - 1] = (1u << grid) + 1;
  EXPECT_FALSE(Diamond::FromCentre(d, grid, out).has_value());
  if (d < kMaxDim) {
    Point extra = c;
    extra[d] = 1;
    EXPECT_FALSE(Diamond::FromCentre(d, grid, extra).has_value());
  }
  EXPECT_FALSE(Diamond::FromCentre(d, 0, Point{}).has_value());
  EXPECT_FALSE(Diamond::FromCentre(d, MaxGridLevel(d) + 1, c).has_value());
  EXPECT_TRUE(Diamond::FromCentre(d, MaxGridLevel(d), c).has_value());
  EXPECT_FALSE(Diamond::FromCentre(1, grid, c).has_value());
  EXPECT_FALSE(Diamond::FromCentre(kMaxDim + 1, grid, c).has_value());
}

// Number of even axes whose coordinate is strictly inside the domain, i.e.
// the sectors of the diamond that lie in the domain are 2^this.
int InteriorEvenAxes(const Diamond& dm) {
  int n = 0;
  for (int k = 0; k < dm.dim(); ++k) {
    if ((dm.odd_axes() >> k) & 1u) continue;
    if (dm.centre()[k] != 0 && dm.centre()[k] != (1u << dm.grid())) ++n;
  }
  return n;
}

bool IsInterior(const Diamond& dm) {
  return InteriorEvenAxes(dm) == dm.cls();
}

TEST_P(DiamondGrid, SimplicesTileTheDomain) {
  const auto [d, grid] = GetParam();
  int interior_seen = 0;
  for (const auto& [key, dm] : AllDiamonds()) {
    const Point& c = dm.centre();
    const int i = dm.cls();
    const int64_t h = int64_t{1} << dm.scale();
    const std::string what = PointToString(d, c) + " class " + std::to_string(i);
    std::vector<SimplexPoints> simplices;
    std::vector<int> parent_of;
    std::vector<Point> sector_of;
    dm.ForEachSimplex([&](int parent, const Point& sector, const SimplexPoints& s) {
      simplices.push_back(s);
      parent_of.push_back(parent);
      sector_of.push_back(sector);
    });
    // Simplices() is the same list.
    const std::vector<SimplexPoints> listed = dm.Simplices();
    ASSERT_EQ(listed.size(), simplices.size());
    for (size_t t = 0; t < listed.size(); ++t) {
      for (int v = 0; v <= d; ++v) ASSERT_EQ(listed[t][v], simplices[t][v]);
    }

    // Count: (d-i)! i! 2^i for an interior diamond; a boundary one loses
    // the sectors outside the domain.
    const int64_t expect_count =
        Factorial(d - i) * Factorial(i) * (int64_t{1} << InteriorEvenAxes(dm));
    ASSERT_EQ(static_cast<int64_t>(simplices.size()), expect_count) << what;
    if (IsInterior(dm)) {
      ++interior_seen;
      ASSERT_EQ(static_cast<int64_t>(simplices.size()), Diamond::SimplexCount(d, i)) << what;
    }

    // d! times the volume of the whole diamond: its domain is the free sum
    // of the spine cube (dim d-i) and the cube of the even axes (dim i),
    // both of side 2h, so d! vol = (d-i)! i! (2h)^d.
    const unsigned __int128 diamond_volume =
        static_cast<unsigned __int128>(Factorial(d - i) * Factorial(i))
        << (d * (dm.scale() + 1));
    const SimplexMesh mesh = MeshOf(d, grid, simplices);
    unsigned __int128 sum = 0;
    const auto [a, b] = dm.Spine();
    for (size_t t = 0; t < simplices.size(); ++t) {
      const SimplexPoints& s = simplices[t];
      // The spine is {vertex 0, vertex d - i}, in the order that makes the
      // simplex positively oriented.
      ASSERT_TRUE((s[0] == a && s[d - i] == b) || (s[0] == b && s[d - i] == a)) << what;
      ASSERT_GT(SignedScaledVolume(mesh, t), 0) << what << ": simplex " << t
                                                << " is not positively oriented";
      const unsigned __int128 vol = ScaledVolume(mesh, t);
      // Each simplex has (diamond volume) / (number of simplices).
      ASSERT_TRUE(vol * static_cast<unsigned __int128>(Diamond::SimplexCount(d, i)) ==
                  diamond_volume)
          << what;
      sum += vol;
      // Inside the domain and inside the diamond (gauge of the free sum:
      // max over odd axes + max over even axes of |x - c| <= h).
      for (int v = 0; v <= d; ++v) {
        ASSERT_TRUE(InDomain(d, grid, s[v])) << what;
        int64_t odd_max = 0, even_max = 0;
        for (int k = 0; k < d; ++k) {
          const int64_t off = std::abs(int64_t{s[v][k]} - int64_t{c[k]});
          int64_t& m = ((dm.odd_axes() >> k) & 1u) ? odd_max : even_max;
          m = std::max(m, off);
        }
        ASSERT_LE(odd_max + even_max, h) << what;
        // Inside its sector: the cube of side 2h centred at the sector.
        for (int k = 0; k < d; ++k) {
          ASSERT_LE(std::abs(int64_t{s[v][k]} - int64_t{sector_of[t][k]}), h) << what;
        }
      }
      // The sector is the centre of a cube of level cube_level().
      for (int k = 0; k < d; ++k) {
        ASSERT_EQ(RefTrailingZeros(sector_of[t][k], grid), dm.scale()) << what;
      }
      if (i == 0) {
        ASSERT_EQ(sector_of[t], c) << what;
      }
    }
    if (IsInterior(dm)) {
      ASSERT_TRUE(sum == diamond_volume) << what;
    } else {
      ASSERT_TRUE(sum * (1u << i) == diamond_volume << InteriorEvenAxes(dm)) << what;
    }

    // Conforming among themselves. A facet is on the diamond's boundary iff
    // it misses a spine endpoint: a facet holding the whole spine passes
    // through the central vertex, which is interior to the diamond.
    std::vector<Key> all_facets;
    const uint64_t ka = PackPoint(d, a), kb = PackPoint(d, b);
    for (const SimplexPoints& s : simplices) {
      for (int skip = 0; skip <= d; ++skip) {
        Key f;
        f.fill(kPad);
        int n = 0;
        for (int v = 0; v <= d; ++v) {
          if (v != skip) f[n++] = PackPoint(d, s[v]);
        }
        std::sort(f.begin(), f.end());
        all_facets.push_back(f);
      }
    }
    std::sort(all_facets.begin(), all_facets.end());
    for (size_t r = 0; r < all_facets.size();) {
      const Key& f = all_facets[r];
      size_t end = r;
      while (end < all_facets.size() && all_facets[end] == f) ++end;
      const int n = static_cast<int>(end - r);
      r = end;
      const bool holds_spine = std::count(f.begin(), f.begin() + d, ka) &&
                               std::count(f.begin(), f.begin() + d, kb);
      if (!holds_spine) {
        ASSERT_EQ(n, 1) << what << ": boundary facet shared";
        continue;
      }
      if (n == 2) continue;
      ASSERT_EQ(n, 1) << what;
      // Unmatched facets through the spine lie on the domain's boundary:
      // all their vertices share a coordinate 0 or 2^grid.
      ASSERT_FALSE(IsInterior(dm)) << what << ": unmatched interior facet";
      bool on_wall = false;
      for (int k = 0; k < d && !on_wall; ++k) {
        for (uint32_t wall : {0u, 1u << grid}) {
          bool all = true;
          for (int v = 0; v < d; ++v) all = all && UnpackPoint(d, f[v])[k] == wall;
          on_wall = on_wall || all;
        }
      }
      ASSERT_TRUE(on_wall) << what;
    }
    // No two simplices are the same.
    std::vector<Key> distinct;
    for (const SimplexPoints& s : simplices) distinct.push_back(KeyOf(d, s));
    std::sort(distinct.begin(), distinct.end());
    ASSERT_TRUE(std::adjacent_find(distinct.begin(), distinct.end()) == distinct.end()) << what;

    // Parent indices: -1 only for the root; otherwise an index into
    // Parents() whose central vertex is a vertex of the simplex (it was
    // introduced by that parent's refinement): m_1 for class i > 0, y_1 for
    // class 0.
    const std::vector<Point> parents = dm.Parents();
    std::vector<int64_t> per_parent(parents.size(), 0);
    const bool root = i == 0 && dm.scale() == grid - 1;
    for (size_t t = 0; t < simplices.size(); ++t) {
      if (root) {
        ASSERT_EQ(parent_of[t], -1) << what;
        continue;
      }
      ASSERT_GE(parent_of[t], 0) << what;
      ASSERT_LT(parent_of[t], static_cast<int>(parents.size())) << what;
      ++per_parent[parent_of[t]];
      const Point& p = parents[parent_of[t]];
      ASSERT_EQ(simplices[t][i == 0 ? 1 : d - i + 1], p) << what;
    }
    // Each parent in the domain contributes: class 0: (d-1)! Kuhn
    // simplices; class i: (d-i)! (i-1)! per sector on its side.
    for (size_t p = 0; p < parents.size(); ++p) {
      if (i == 0) {
        EXPECT_EQ(per_parent[p], Factorial(d - 1)) << what;
      } else if (IsInterior(dm)) {
        EXPECT_EQ(per_parent[p], Factorial(d - i) * Factorial(i - 1) << (i - 1)) << what;
      } else {
        EXPECT_GT(per_parent[p], 0) << what;
      }
    }
  }
  EXPECT_GT(interior_seen, 0);
}

TEST_P(DiamondGrid, ParentsAndChildren) {
  const auto [d, grid] = GetParam();
  const std::map<uint64_t, Diamond> all = AllDiamonds();
  for (const auto& [key, dm] : all) {
    const Point& c = dm.centre();
    const int i = dm.cls();
    const int s = dm.scale();
    const int64_t h = int64_t{1} << s;
    const std::string what = PointToString(d, c) + " class " + std::to_string(i);
    const unsigned odd = dm.odd_axes();
    const auto [a, b] = dm.Spine();

    // Expected parents, from the header's description.
    std::set<uint64_t> want_parents;
    if (i == 0) {
      if (s != grid - 1) {
        for (int k = 0; k < d; ++k) {
          Point p = a;  // the corner c + h tau ...
          p[k] = b[k];  // ... with axis k moved to the other side
          want_parents.insert(PackPoint(d, p));
        }
      }
    } else {
      for (int k = 0; k < d; ++k) {
        if ((odd >> k) & 1u) continue;
        for (int64_t off : {-h, h}) {
          const int64_t v = int64_t{c[k]} + off;
          if (v < 0 || v > (int64_t{1} << grid)) continue;
          Point p = c;
          p[k] = static_cast<uint32_t>(v);
          want_parents.insert(PackPoint(d, p));
        }
      }
    }
    const std::vector<Point> parents = dm.Parents();
    std::set<uint64_t> got_parents;
    for (const Point& p : parents) got_parents.insert(PackPoint(d, p));
    ASSERT_EQ(got_parents.size(), parents.size()) << what << ": repeated parent";
    ASSERT_EQ(got_parents, want_parents) << what;
    if (i == 0) {
      ASSERT_EQ(parents.size(), s == grid - 1 ? 0u : static_cast<size_t>(d)) << what;
    } else if (IsInterior(dm)) {
      ASSERT_EQ(parents.size(), static_cast<size_t>(2 * i)) << what;
    }
    for (const Point& p : parents) {
      auto it = all.find(PackPoint(d, p));
      ASSERT_NE(it, all.end()) << what << ": parent " << PointToString(d, p);
      const Diamond& pd = it->second;
      if (i == 0) {
        EXPECT_EQ(pd.cls(), d - 1) << what;
        EXPECT_EQ(pd.scale(), s + 1) << what;
      } else {
        EXPECT_EQ(pd.cls(), i - 1) << what;
        EXPECT_EQ(pd.scale(), s) << what;
      }
    }

    // Expected children.
    std::set<uint64_t> want_children;
    if (i < d - 1) {
      for (int k = 0; k < d; ++k) {
        if (!((odd >> k) & 1u)) continue;
        for (int64_t off : {-h, h}) {
          Point p = c;
          p[k] = static_cast<uint32_t>(int64_t{c[k]} + off);
          want_children.insert(PackPoint(d, p));
        }
      }
    } else if (s >= 1) {
      for (unsigned sg = 0; sg < (1u << d); ++sg) {
        Point p = c;
        bool inside = true;
        for (int k = 0; k < d; ++k) {
          const int64_t v = int64_t{c[k]} + (((sg >> k) & 1u) ? h / 2 : -h / 2);
          inside = inside && v >= 0 && v <= (int64_t{1} << grid);
          p[k] = static_cast<uint32_t>(v);
        }
        if (inside) want_children.insert(PackPoint(d, p));
      }
    }
    const std::vector<Point> children = dm.Children();
    std::set<uint64_t> got_children;
    for (const Point& p : children) got_children.insert(PackPoint(d, p));
    ASSERT_EQ(got_children.size(), children.size()) << what << ": repeated child";
    ASSERT_EQ(got_children, want_children) << what;
    if (i < d - 1) {
      ASSERT_EQ(children.size(), static_cast<size_t>(2 * (d - i))) << what;
    } else if (s >= 1 && IsInterior(dm)) {
      ASSERT_EQ(children.size(), size_t{1} << d) << what;
    }
    for (const Point& p : children) {
      auto it = all.find(PackPoint(d, p));
      ASSERT_NE(it, all.end()) << what << ": child " << PointToString(d, p);
      const Diamond& cd = it->second;
      if (i == d - 1) {
        EXPECT_EQ(cd.cls(), 0) << what;
        EXPECT_EQ(cd.scale(), s - 1) << what;
      } else {
        EXPECT_EQ(cd.cls(), i + 1) << what;
        EXPECT_EQ(cd.scale(), s) << what;
      }
    }
  }
}

// ForEachSimplexUntil visits ForEachSimplex's sequence and stops right
// after the simplex for which f returns true.
TEST_P(DiamondGrid, ForEachSimplexUntilStopsWhereAsked) {
  for (const auto& [key, dm] : AllDiamonds()) {
    std::vector<SimplexPoints> all;
    dm.ForEachSimplex([&](int, const Point&, const SimplexPoints& s) { all.push_back(s); });
    for (size_t stop = 0; stop <= all.size(); ++stop) {
      std::vector<SimplexPoints> seen;
      const bool stopped = dm.ForEachSimplexUntil([&](int, const Point&, const SimplexPoints& s) {
        seen.push_back(s);
        return seen.size() == stop;
      });
      const size_t want = stop == 0 ? all.size() : stop;
      ASSERT_EQ(stopped, stop != 0) << key << " stop " << stop;
      ASSERT_EQ(seen.size(), want) << key;
      ASSERT_TRUE(std::equal(seen.begin(), seen.end(), all.begin())) << key;
    }
  }
}

// ParentSlot against its definition, and ForEachChild's slots against
// ParentSlot of each child: the encoding builds its masks from these slots.
TEST_P(DiamondGrid, ParentSlotsAndChildSlotsAgree) {
  const auto [d, grid] = GetParam();
  const std::map<uint64_t, Diamond> all = AllDiamonds();
  int64_t pairs = 0;
  for (const auto& [key, dm] : all) {
    const Point& c = dm.centre();
    const std::string what = PointToString(d, c) + " class " + std::to_string(dm.cls());
    const std::vector<Point> parents = dm.Parents();
    std::set<int> slots;
    for (size_t j = 0; j < parents.size(); ++j) {
      const int slot = dm.ParentSlot(parents[j]);
      ASSERT_GE(slot, 0) << what;
      ASSERT_LT(slot, 2 * d) << what;
      slots.insert(slot);
      if (dm.cls() == 0) {
        EXPECT_EQ(slot, static_cast<int>(j)) << what;
        continue;
      }
      std::vector<int> even;
      for (int k = 0; k < d; ++k) {
        if (!((dm.odd_axes() >> k) & 1u)) even.push_back(k);
      }
      ASSERT_LT(slot / 2, static_cast<int>(even.size())) << what;
      Point want = c;
      const int64_t h = int64_t{1} << dm.scale();
      want[even[slot / 2]] = static_cast<uint32_t>(c[even[slot / 2]] + (slot % 2 ? h : -h));
      EXPECT_EQ(want, parents[j]) << what << " slot " << slot;
    }
    EXPECT_EQ(slots.size(), parents.size()) << what << ": two parents share a slot";

    std::vector<Point> children;
    dm.ForEachChild([&](const Point& child, int slot) {
      children.push_back(child);
      const auto cd = Diamond::FromCentre(d, grid, child);
      ASSERT_TRUE(cd.has_value()) << what;
      EXPECT_EQ(slot, cd->ParentSlot(c)) << what << " child " << PointToString(d, child);
      ++pairs;
    });
    EXPECT_EQ(children, dm.Children()) << what;
  }
  EXPECT_GT(pairs, 0);
}

TEST_P(DiamondGrid, ParentChildRelationIsSymmetric) {
  const auto [d, grid] = GetParam();
  const std::map<uint64_t, Diamond> all = AllDiamonds();
  std::set<std::pair<uint64_t, uint64_t>> down, up;  // (parent, child)
  for (const auto& [key, dm] : all) {
    for (const Point& ch : dm.Children()) down.insert({key, PackPoint(d, ch)});
    // Diamonds at scale 0 of class d-1 have their children on a finer grid;
    // their parents link to them, but nothing links up from there.
    for (const Point& p : dm.Parents()) up.insert({PackPoint(d, p), key});
  }
  EXPECT_EQ(down, up);
  EXPECT_FALSE(down.empty());
}

TEST_P(DiamondGrid, RefinementBisectsIntoChildren) {
  const auto [d, grid] = GetParam();
  const std::map<uint64_t, Diamond> all = AllDiamonds();
  int checked = 0;
  for (const auto& [key, dm] : all) {
    const int i = dm.cls();
    const std::string what = PointToString(d, dm.centre()) + " class " + std::to_string(i);
    const std::vector<Point> children = dm.Children();
    if (children.empty()) {
      // Only the finest diamonds of class d-1 have no children on this grid.
      ASSERT_EQ(i, d - 1) << what;
      ASSERT_EQ(dm.scale(), 0) << what;
      continue;
    }
    // Bisect each simplex at the central vertex: replace one spine end.
    std::vector<Key> halves;
    for (const SimplexPoints& s : dm.Simplices()) {
      SimplexPoints lo = s, hi = s;
      lo[0] = dm.centre();
      hi[d - i] = dm.centre();
      halves.push_back(KeyOf(d, lo));
      halves.push_back(KeyOf(d, hi));
    }
    std::vector<Key> from_children;
    for (const Point& ch : children) {
      const Diamond& cd = all.at(PackPoint(d, ch));
      const std::vector<Point> cparents = cd.Parents();
      cd.ForEachSimplex([&](int parent, const Point&, const SimplexPoints& s) {
        ASSERT_GE(parent, 0) << what;
        if (cparents[parent] == dm.centre()) from_children.push_back(KeyOf(d, s));
      });
    }
    std::sort(halves.begin(), halves.end());
    std::sort(from_children.begin(), from_children.end());
    ASSERT_EQ(from_children.size(), halves.size()) << what;
    ASSERT_TRUE(from_children == halves) << what;
    ++checked;
  }
  EXPECT_GT(checked, 0);
}

INSTANTIATE_TEST_SUITE_P(Grids, DiamondGrid, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<GridCase>& info) {
                           return absl::StrCat("d", info.param.d, "grid", info.param.grid);
                         });

TEST(Diamond, SimplexCountFormula) {
  // (d-i)! i! 2^i, hand-checked values: a square (2), a rhombus (2), a
  // cube (6), a square bipyramid (4), an octahedron around an edge (8).
  EXPECT_EQ(Diamond::SimplexCount(2, 0), 2);
  EXPECT_EQ(Diamond::SimplexCount(2, 1), 2);
  EXPECT_EQ(Diamond::SimplexCount(3, 0), 6);
  EXPECT_EQ(Diamond::SimplexCount(3, 1), 4);
  EXPECT_EQ(Diamond::SimplexCount(3, 2), 8);
  EXPECT_EQ(Diamond::SimplexCount(4, 3), 1 * 6 * 8);
  EXPECT_EQ(Diamond::SimplexCount(5, 4), 1 * 24 * 16);
}

TEST(Diamond, HandChecked2D) {
  // Grid of level 2 (0..4). The root: centre (2,2), class 0, scale 1.
  const Diamond root = *Diamond::FromCentre(2, 2, Point{2, 2});
  EXPECT_EQ(root.cls(), 0);
  EXPECT_EQ(root.scale(), 1);
  EXPECT_TRUE(root.Parents().empty());
  EXPECT_EQ(root.Children().size(), 4u);  // the four edge midpoints
  EXPECT_EQ(root.Simplices().size(), 2u);
  // The edge midpoint (2,0): class 1, scale 1, on the boundary: one sector.
  const Diamond edge = *Diamond::FromCentre(2, 2, Point{2, 0});
  EXPECT_EQ(edge.cls(), 1);
  EXPECT_EQ(edge.scale(), 1);
  EXPECT_EQ(edge.Parents().size(), 1u);
  EXPECT_EQ(edge.Parents()[0], (Point{2, 2}));
  EXPECT_EQ(edge.Simplices().size(), 1u);  // the half of the rhombus inside
  // Its children are the 0-diamonds of the two level-2 cubes below it:
  // centres (1,1) and (3,1).
  std::set<uint64_t> kids;
  for (const Point& p : edge.Children()) kids.insert(PackPoint(2, p));
  EXPECT_EQ(kids, (std::set<uint64_t>{PackPoint(2, Point{1, 1}), PackPoint(2, Point{3, 1})}));
  // (1,1): class 0 scale 0, spine from the even corner (0,0) to (2,2).
  const Diamond cube = *Diamond::FromCentre(2, 2, Point{1, 1});
  EXPECT_EQ(cube.Spine().first, (Point{0, 0}));
  EXPECT_EQ(cube.Spine().second, (Point{2, 2}));
  // (3,1): the mirror image: spine from (4,0) to (2,2).
  const Diamond mirror = *Diamond::FromCentre(2, 2, Point{3, 1});
  EXPECT_EQ(mirror.Spine().first, (Point{4, 0}));
  EXPECT_EQ(mirror.Spine().second, (Point{2, 2}));
}

}  // namespace
}  // namespace diamesh
