#include "core/error_refinement.h"

#include "core/grid_bits.h"
#include "core/grid_sampling.h"
#include "core/interpolation_error.h"

namespace diamesh {

absl::StatusOr<CubeMesh> RefineCubesByError(const ScalarField& field, int N, double epsilon) {
  if (absl::Status st = CheckVertexGrid(field, N); !st.ok()) return st;
  return RefineWhile(field.dim, N, [&](const Cube& c) {
    return CubeError(field, N, c, epsilon) > epsilon;
  });
}

absl::StatusOr<DiamondHierarchy> RefineDiamondsByError(const ScalarField& field, int N,
                                                       double epsilon) {
  if (absl::Status st = CheckVertexGrid(field, N); !st.ok()) return st;
  const int d = field.dim;
  const absl::StatusOr<DiamondHierarchy> empty = DiamondHierarchy::Create(d, N);
  if (!empty.ok()) return empty.status();
  // Bitmaps over the field's own grid (1/32 of the field's size): a hash
  // set of the refined diamonds missed the cache on every probe once the
  // hierarchy outgrew it.
  GridBits refined(d, N);
  // A leaf is pushed once per refined parent (up to 2d times), and its
  // error does not change: remember the ones found within epsilon.
  GridBits within(d, N);
  std::vector<Point> order;  // refined centres, parents first
  std::vector<Point> work{empty->Root()};
  std::vector<std::pair<Point, bool>> stack;
  while (!work.empty()) {
    const Point c = work.back();
    work.pop_back();
    if (refined.Test(c) || within.Test(c)) continue;
    const Diamond dm = *Diamond::FromCentre(d, N, c);
    if (dm.cls() == d - 1 && dm.scale() == 0) continue;  // finest
    if (!(DiamondError(field, N, dm, epsilon) > epsilon)) {
      within.Set(c);
      continue;
    }
    // Refine c with its closure, and queue the children of every diamond
    // this refines.
    RefineWithClosure(
        d, N, c, [&](const Point& p) { return refined.Test(p); },
        [&](const Diamond& p) {
          refined.Set(p.centre());
          order.push_back(p.centre());
          p.ForEachChild([&](const Point& child, int) { work.push_back(child); });
        },
        stack);
  }
  return DiamondHierarchy::FromRefined(d, N, order);
}

}  // namespace diamesh
