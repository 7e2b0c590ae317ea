// A hierarchy of diamonds over the grid of (2^N + 1)^d vertices, and the
// diamond meshes Sigma_d it extracts (Section 4.2 of Weiss & De Floriani).
//
// The state is the set of refined diamonds, kept closed under the
// dependency relation: every refined diamond has all its parents refined.
// The mesh is then conforming: its simplices are, for every refined diamond
// p and every child c of p that is not refined, the simplices of c made by
// p (and the root's d! Kuhn simplices while the root is not refined).
//
// Every diamond with children can be refined. The class-(d-1), scale-0
// diamonds have none on this grid: their children would be centred at
// half-grid points. A hierarchy meant to reach the cells of a (2^N + 1)^d
// sample grid is therefore built over grid N + 1 (RefineDiamondsByError).
#ifndef DIAMESH_CORE_HIERARCHY_DIAMOND_HIERARCHY_H_
#define DIAMESH_CORE_HIERARCHY_DIAMOND_HIERARCHY_H_

#include <array>
#include <utility>
#include <vector>

#include "absl/container/flat_hash_set.h"
#include "absl/status/statusor.h"
#include "core/bisection/diamond.h"
#include "core/encoding/diamond_encoding.h"

namespace diamesh {

// Refines the diamond centred at c with its closure, depth first: calls
// refine(dm) for c and every unrefined ancestor, each after its parents.
// is_refined(p) must see the effect of refine. [in] c: a diamond centre of
// the grid; [in,out] stack: scratch, reused between calls.
template <typename IsRefined, typename Refine>
void RefineWithClosure(int d, int grid, const Point& c, IsRefined&& is_refined, Refine&& refine,
                       std::vector<std::pair<Point, bool>>& stack) {
  stack.assign(1, {c, false});
  while (!stack.empty()) {
    const auto [p, expanded] = stack.back();
    stack.pop_back();
    if (is_refined(p)) continue;
    const Diamond dm = *Diamond::FromCentre(d, grid, p);
    if (expanded) {
      refine(dm);
      continue;
    }
    stack.push_back({p, true});
    dm.ForEachParent([&](const Point& q) {
      if (!is_refined(q)) stack.push_back({q, false});
    });
  }
}

// Refinement of leaves by a test: Sigma_d by error (RefineDiamondsByError),
// the server's refine_to_error and refine_box, a level of detail. Takes
// centres from work (a stack); one that is not refined and whose diamond
// passes should_refine(dm) is refined with its closure by
// refine(c, on_refined), which calls on_refined(dm) for every diamond it
// refines; their children join work. Ends when work is empty, or at
// refine's first error, which it returns.
//   is_refined(const Point&) -> bool, should_refine(const Diamond&) -> bool,
//   refine(const Point&, on_refined) -> absl::Status.
template <typename IsRefined, typename ShouldRefine, typename Refine>
absl::Status RefineLeavesWhile(int d, int grid, std::vector<Point>& work, IsRefined&& is_refined,
                               ShouldRefine&& should_refine, Refine&& refine) {
  auto on_refined = [&](const Diamond& p) {
    p.ForEachChild([&](const Point& child, int) { work.push_back(child); });
  };
  while (!work.empty()) {
    const Point c = work.back();
    work.pop_back();
    if (is_refined(c)) continue;
    if (!should_refine(*Diamond::FromCentre(d, grid, c))) continue;
    if (absl::Status st = refine(c, on_refined); !st.ok()) return st;
  }
  return absl::OkStatus();
}

class DiamondHierarchy {
 public:
  // [in] d in [kMinDim, kMaxDim], grid = N in [1, MaxGridLevel(d)].
  static absl::StatusOr<DiamondHierarchy> Create(int d, int grid);
  // The hierarchy whose mesh the records encode: the refined set is the
  // upward closure of the parents of the present parts. INVALID_ARGUMENT if
  // the records are not exactly that mesh (e.g. a Sigma_h triangulation).
  static absl::StatusOr<DiamondHierarchy> FromRecords(const DiamondRecords& records);
  // The hierarchy whose refined diamonds are exactly refined (repeats
  // allowed). INVALID_ARGUMENT if one is no refinable diamond centre of the
  // grid, or the set is not closed: a refined diamond's parent is missing;
  // RESOURCE_EXHAUSTED for 2^32 or more entries.
  static absl::StatusOr<DiamondHierarchy> FromRefined(int d, int grid,
                                                      const std::vector<Point>& refined);

  int dim() const { return d_; }
  int grid() const { return grid_; }
  Point Root() const;
  size_t num_refined() const { return sorted_.size() + refined_.size(); }
  bool IsRefined(const Point& c) const;

  // Bisection depth: the root is 0 and each refinement adds one.
  static int Depth(const Diamond& dm) {
    return (dm.grid() - 1 - dm.scale()) * dm.dim() + dm.cls();
  }

  // Refines the diamond centred at c after its unrefined ancestors.
  // [out] the diamonds refined by this call, ancestors first (empty if c was
  // already refined). INVALID_ARGUMENT if c is no diamond centre, or is at
  // the finest scale (class d-1, scale 0: no children).
  absl::StatusOr<std::vector<Point>> Refine(const Point& c);
  // Undoes the refinement of c. FAILED_PRECONDITION if c is not refined or
  // one of its children is.
  absl::Status Coarsen(const Point& c);

  // The unrefined diamond whose simplices hold the point x in [0,1]^d (ties
  // on shared faces go to the first simplex found).
  Point LocateLeaf(const std::array<double, kMaxDim>& x) const;

  // The present parts of the diamond centred at c (all zero when c is
  // refined or has no refined parent): the record c has in Encode(), for
  // incremental updates. After Refine or Coarsen, only the records of the
  // diamonds it touched and of their children change.
  Mask MaskOf(const Point& c) const;

  // The current mesh Sigma_d as records (sorted, valid).
  DiamondRecords Encode() const;
  // The refined diamonds' centres, in no particular order.
  std::vector<Point> RefinedCentres() const;
  // An estimate of the heap bytes the refined set holds.
  size_t MemoryBytes() const {
    return sorted_.capacity() * sizeof(uint64_t) + refined_.capacity() * (sizeof(uint64_t) + 1);
  }

 private:
  // Moves a sorted form into the hash set, before an edit (no-op in the
  // hash form).
  void ToHashForm();

  int d_ = 0, grid_ = 0;
  // The refined set has one of two forms; at most one of these is not
  // empty. Refine and Coarsen edit a hash set of packed centres.
  // FromRefined builds the sorted CentreKeys instead, in sequential radix
  // passes (a hash insert misses the cache on every one once the set
  // outgrows it); IsRefined then searches it, and Encode starts from it.
  // The first edit moves it into the hash set.
  absl::flat_hash_set<uint64_t> refined_;  // packed centres (hash form)
  std::vector<uint64_t> sorted_;           // CentreKeys, ascending (sorted form)
};

}  // namespace diamesh

#endif  // DIAMESH_CORE_HIERARCHY_DIAMOND_HIERARCHY_H_
