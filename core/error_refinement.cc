#include "core/error_refinement.h"

#include "absl/container/flat_hash_set.h"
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
  absl::StatusOr<DiamondHierarchy> h = DiamondHierarchy::Create(d, N);
  if (!h.ok()) return h.status();
  std::vector<Point> work{h->Root()};
  // A leaf is pushed once per refined parent (up to 2d times), and its
  // error does not change: remember the ones found within epsilon.
  absl::flat_hash_set<uint64_t> within;
  while (!work.empty()) {
    const Point c = work.back();
    work.pop_back();
    if (h->IsRefined(c)) continue;
    const Diamond dm = *Diamond::FromCentre(d, N, c);
    if (dm.cls() == d - 1 && dm.scale() == 0) continue;  // finest
    const uint64_t key = PackPoint(d, c);
    if (within.contains(key)) continue;
    if (!(DiamondError(field, N, dm, epsilon) > epsilon)) {
      within.insert(key);
      continue;
    }
    absl::StatusOr<std::vector<Point>> done = h->Refine(c);
    if (!done.ok()) return done.status();
    for (const Point& p : *done) {
      for (const Point& child : Diamond::FromCentre(d, N, p)->Children()) work.push_back(child);
    }
  }
  return h;
}

}  // namespace diamesh
