#include "core/validate/delta_check.h"

#include <algorithm>
#include <array>
#include <bit>
#include <string>

#include "absl/container/flat_hash_map.h"
#include "absl/hash/hash.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/grid/exact_det.h"
#include "core/grid/hypercube.h"
#include "core/util/radix_sort.h"

namespace diamesh {
namespace {

std::string Int128String(unsigned __int128 v) {
  if (v == 0) return "0";
  std::string s;
  while (v != 0) {
    s.push_back(static_cast<char>('0' + static_cast<int>(v % 10)));
    v /= 10;
  }
  std::reverse(s.begin(), s.end());
  return s;
}

unsigned __int128 Abs(__int128 v) {
  return v < 0 ? static_cast<unsigned __int128>(-v) : static_cast<unsigned __int128>(v);
}

using Facet = std::array<uint64_t, kMaxDim>;  // d sorted packed points, then zeros

// The simplex's vertices sorted, so that dropping one leaves a sorted facet.
std::array<uint64_t, kMaxDim + 1> SortedSimplex(int d, const uint64_t* s) {
  std::array<uint64_t, kMaxDim + 1> v{};
  std::copy(s, s + d + 1, v.begin());
  for (int j = 1; j <= d; ++j) {  // insertion sort: at most 7 vertices
    for (int k = j; k > 0 && v[k - 1] > v[k]; --k) std::swap(v[k - 1], v[k]);
  }
  return v;
}

Facet FacetOf(int d, const std::array<uint64_t, kMaxDim + 1>& v, int skip) {
  Facet f{};
  for (int j = 0, m = 0; j <= d; ++j) {
    if (j != skip) f[m++] = v[j];
  }
  return f;
}

// Per facet, packed in a uint64: how many removed simplices have it (bits
// 0-1, saturating at 3: more than 2 is an error), how many added ones
// (bits 2-3), and where it first occurs: the set (bit 4), the vertex left
// out (bits 5-7) and the simplex (bits 8-63).
struct FacetEntry {
  static uint64_t First(int set, int skip, size_t simplex) {
    return uint64_t(set) << 4 | uint64_t(skip) << 5 | uint64_t{simplex} << 8;
  }
  static int Count(uint64_t e, int set) { return (e >> (2 * set)) & 3; }
  static void Add(uint64_t& e, int set) {
    if (Count(e, set) < 3) e += uint64_t{1} << (2 * set);
  }
};

// The face of the domain a facet lies in, as 2k + side, or -1.
int DomainFace(int d, int grid, const Facet& f) {
  const uint32_t top = static_cast<uint32_t>(uint64_t{1} << grid);
  Point p[kMaxDim];
  for (int j = 0; j < d; ++j) p[j] = UnpackPoint(d, f[j]);
  for (int k = 0; k < d; ++k) {
    for (int side = 0; side < 2; ++side) {
      const uint32_t at = side ? top : 0;
      bool all = true;
      for (int j = 0; j < d && all; ++j) all = p[j][k] == at;
      if (all) return 2 * k + side;
    }
  }
  return -1;
}

// (d-1)! times the (d-1)-volume of a facet in the face of the domain normal
// to axis k.
unsigned __int128 FacetArea(int d, const Facet& f, int k) {
  Point p[kMaxDim];
  for (int j = 0; j < d; ++j) p[j] = UnpackPoint(d, f[j]);
  GridMatrix a{};
  for (int i = 1; i < d; ++i) {
    int col = 0;
    for (int c = 0; c < d; ++c) {
      if (c == k) continue;
      a[i - 1][col++] = static_cast<int64_t>(p[i][c]) - static_cast<int64_t>(p[0][c]);
    }
  }
  return Abs(ExactDet(d - 1, a));
}

std::string FacetString(int d, const Facet& f) {
  std::vector<std::string> pts;
  for (int j = 0; j < d; ++j) {
    const Point p = UnpackPoint(d, f[j]);
    pts.push_back(absl::StrCat("(", absl::StrJoin(p.begin(), p.begin() + d, ", "), ")"));
  }
  return absl::StrJoin(pts, " ");
}

absl::Status Fail(const std::string& what) {
  return absl::InternalError(absl::StrCat("the change fails the mesh's invariants: ", what));
}


struct DeltaSet {
  const char* name;
  const uint64_t* s;
  size_t n;
};

// Judges the facets one at a time (face pairing, domain coverage; see the
// header): Visit gets each distinct facet's counts in the two sets and
// where it first occurs, Finish compares the coverage of the domain.
class FacetJudge {
 public:
  FacetJudge(int d, int grid, const DeltaSet (&sets)[2]) : d_(d), grid_(grid), sets_(sets) {}

  absl::Status Visit(int removed, int added, int first_set, int skip, size_t simplex) {
    // Most facets are inside one set (count 2): nothing to look at.
    if ((removed == 2 && added == 0) || (removed == 0 && added == 2)) return absl::OkStatus();
    const int count[2] = {removed, added};
    const Facet f = FacetOf(d_, SortedSimplex(d_, sets_[first_set].s + simplex * (d_ + 1)), skip);
    for (int which = 0; which < 2; ++which) {
      if (count[which] > 2) {
        return Fail(absl::StrCat("the facet ", FacetString(d_, f), " is shared by more than 2 ",
                                 sets_[which].name, " simplices"));
      }
    }
    if (count[0] != 1 && count[1] != 1) return absl::OkStatus();  // bounds neither set
    const int face = DomainFace(d_, grid_, f);
    if (face >= 0) {
      for (int which = 0; which < 2; ++which) {
        if (count[which] == 1) area_[which][face] += FacetArea(d_, f, face / 2);
      }
    } else if (count[0] != count[1]) {
      // Inside the domain, a facet that bounds one set bounds the other:
      // the unchanged rest of the mesh meets the region through it.
      const int which = count[0] == 1 ? 0 : 1;
      return Fail(absl::StrCat("the facet ", FacetString(d_, f), " bounds the ", sets_[which].name,
                               " simplices but not the ", sets_[1 - which].name, " ones"));
    }
    return absl::OkStatus();
  }

  absl::Status Finish() const {
    for (int face = 0; face < 2 * d_; ++face) {
      if (area_[0][face] != area_[1][face]) {
        return Fail(absl::StrCat("on the domain's face x", face / 2, " = ", face % 2 ? "1" : "0",
                                 " the removed simplices cover ", Int128String(area_[0][face]),
                                 " and the added ones ", Int128String(area_[1][face]),
                                 " (in units of 1/", d_ - 1, "! grid cells)"));
      }
    }
    return absl::OkStatus();
  }

 private:
  int d_, grid_;
  const DeltaSet (&sets_)[2];
  std::array<std::array<unsigned __int128, 2 * kMaxDim>, 2> area_{};
};

// Exact: facets keyed by their vertices in a hash map.
absl::Status CheckFacetsExact(int d, int grid, const DeltaSet (&sets)[2]) {
  absl::flat_hash_map<Facet, uint64_t> facets;
  facets.reserve((sets[0].n + sets[1].n) * (d + 1));
  for (int set = 0; set < 2; ++set) {
    for (size_t i = 0; i < sets[set].n; ++i) {
      const auto v = SortedSimplex(d, sets[set].s + i * (d + 1));
      for (int skip = 0; skip <= d; ++skip) {
        auto [it, fresh] = facets.try_emplace(FacetOf(d, v, skip), FacetEntry::First(set, skip, i));
        FacetEntry::Add(it->second, set);
      }
    }
  }
  FacetJudge judge(d, grid, sets);
  for (const auto& [f, e] : facets) {
    absl::Status st = judge.Visit(FacetEntry::Count(e, 0), FacetEntry::Count(e, 1), (e >> 4) & 1,
                                  (e >> 5) & 7, e >> 8);
    if (!st.ok()) return st;
  }
  return judge.Finish();
}

// Fast: facets by a 64-bit fingerprint of their vertices, radix-sorted so
// that equal ones are adjacent (sequential passes; a hash map of the facets
// misses the cache twice per facet, which made this check most of a
// commit's time in 6D). False only if the exact check would be, or two
// facets share a fingerprint.
absl::Status CheckFacetsByFingerprint(int d, int grid, const DeltaSet (&sets)[2]) {
  const size_t n = (sets[0].n + sets[1].n) * (d + 1);
  std::vector<KeyValue> items(n), scratch(n);
  const absl::Hash<Facet> fingerprint;
  size_t at = 0;
  for (int set = 0; set < 2; ++set) {
    for (size_t i = 0; i < sets[set].n; ++i) {
      const auto v = SortedSimplex(d, sets[set].s + i * (d + 1));
      for (int skip = 0; skip <= d; ++skip) {
        // value: set (bit 0), skip (bits 1-3), simplex (bits 4-31).
        items[at++] = {fingerprint(FacetOf(d, v, skip)),
                       static_cast<uint32_t>(set | skip << 1 | i << 4)};
      }
    }
  }
  FacetJudge judge(d, grid, sets);
  absl::Status st;
  RadixSortInRuns(items.data(), scratch.data(), n, 64, [&](const KeyValue* run, size_t m) {
    for (size_t g = 0; g < m && st.ok();) {
      size_t e = g;
      int count[2] = {0, 0};
      for (; e < m && run[e].key == run[g].key; ++e) ++count[run[e].value & 1];
      const uint32_t first = run[g].value;
      st = judge.Visit(std::min(count[0], 3), std::min(count[1], 3), first & 1, (first >> 1) & 7,
                       first >> 4);
      g = e;
    }
  });
  if (!st.ok()) return st;
  return judge.Finish();
}

}  // namespace

absl::Status CheckDeltaFacets(int d, int grid, const uint64_t* removed, size_t n_removed,
                              const uint64_t* added, size_t n_added, bool exact) {
  const DeltaSet sets[2] = {{"removed", removed, n_removed}, {"added", added, n_added}};
  return exact ? CheckFacetsExact(d, grid, sets) : CheckFacetsByFingerprint(d, grid, sets);
}

__int128 PackedSimplexDet(int d, const uint64_t* v) {
  const Point o = UnpackPoint(d, v[0]);
  GridMatrix a{};
  for (int i = 1; i <= d; ++i) {
    const Point p = UnpackPoint(d, v[i]);
    for (int k = 0; k < d; ++k) a[i - 1][k] = static_cast<int64_t>(p[k]) - static_cast<int64_t>(o[k]);
  }
  return ExactDet(d, a);
}

absl::Status CheckSimplexDelta(int d, int grid, const uint64_t* removed, size_t n_removed,
                               const uint64_t* added, size_t n_added) {
  const DeltaSet sets[2] = {{"removed", removed, n_removed}, {"added", added, n_added}};
  unsigned __int128 volume[2] = {0, 0};
  for (int which = 0; which < 2; ++which) {
    const DeltaSet& set = sets[which];
    for (size_t i = 0; i < set.n; ++i) {
      const __int128 det = PackedSimplexDet(d, set.s + i * (d + 1));
      if (det == 0) {
        Facet f{};
        std::copy(set.s + i * (d + 1), set.s + i * (d + 1) + d, f.begin());
        return Fail(absl::StrCat("an ", set.name, " simplex is degenerate (its first ", d,
                                 " vertices: ", FacetString(d, f), ")"));
      }
      // What diamesh adds it makes positively oriented; what it removes may
      // come from a store written before that held.
      if (det < 0 && which == 1) {
        Facet f{};
        std::copy(set.s + i * (d + 1), set.s + i * (d + 1) + d, f.begin());
        return Fail(absl::StrCat("added simplex ", i, " is negatively oriented (its first ", d,
                                 " vertices: ", FacetString(d, f), ")"));
      }
      volume[which] += Abs(det);
    }
  }
  if (volume[0] != volume[1]) {
    return Fail(absl::StrCat("the removed simplices' volume is ", Int128String(volume[0]),
                             " and the added ones' ", Int128String(volume[1]), " (in units of 1/",
                             d, "! grid cells; ", n_removed, " removed, ", n_added, " added)"));
  }
  // Facets by a 64-bit fingerprint first, which is fast; a failure is
  // confirmed with the facets themselves before it is reported, so a
  // collision never refuses a good change (a bad one passes only if its
  // facets collide, odds of about n / 2^64).
  // (The fingerprints need the simplex index in 28 bits; a larger change,
  // far beyond any message size, takes the exact path at once.)
  const size_t facets = (n_removed + n_added) * (d + 1);
  absl::Status st = facets < (size_t{1} << 31) && n_removed + n_added < (size_t{1} << 28)
                        ? CheckFacetsByFingerprint(d, grid, sets)
                        : absl::UnknownError("");
  if (!st.ok()) st = CheckFacetsExact(d, grid, sets);
  return st;
}

}  // namespace diamesh
