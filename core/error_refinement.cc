#include "core/error_refinement.h"

#include "core/grid_sampling.h"
#include "core/interpolation_error.h"

namespace diamesh {

absl::StatusOr<CubeMesh> RefineCubesByError(const ScalarField& field, int N, double epsilon) {
  if (absl::Status st = CheckVertexGrid(field, N); !st.ok()) return st;
  return RefineWhile(field.dim, N, [&](const Cube& c) {
    return CubeError(field, N, c, epsilon) > epsilon;
  });
}

namespace {

// One bit per point of the (2^N + 1)^d grid, indexed like the field's
// samples. The field holds 32 bits per point already, so this costs 1/32
// of it; a hash set of the refined diamonds missed the cache on every
// probe once the hierarchy outgrew it.
class GridBits {
 public:
  explicit GridBits(const ScalarField& field)
      : field_(field), bits_((field.SampleCount() + 63) / 64, 0) {}
  bool Test(const Point& p) const {
    const int64_t i = Index(p);
    return (bits_[i >> 6] >> (i & 63)) & 1u;
  }
  void Set(const Point& p) {
    const int64_t i = Index(p);
    bits_[i >> 6] |= uint64_t{1} << (i & 63);
  }

 private:
  int64_t Index(const Point& p) const {
    int64_t i = 0;
    for (int k = 0; k < field_.dim; ++k) i += p[k] * field_.Stride(k);
    return i;
  }
  const ScalarField& field_;
  std::vector<uint64_t> bits_;
};

}  // namespace

absl::StatusOr<DiamondHierarchy> RefineDiamondsByError(const ScalarField& field, int N,
                                                       double epsilon) {
  if (absl::Status st = CheckVertexGrid(field, N); !st.ok()) return st;
  const int d = field.dim;
  const absl::StatusOr<DiamondHierarchy> empty = DiamondHierarchy::Create(d, N);
  if (!empty.ok()) return empty.status();
  GridBits refined(field);
  // A leaf is pushed once per refined parent (up to 2d times), and its
  // error does not change: remember the ones found within epsilon.
  GridBits within(field);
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
          for (const Point& child : p.Children()) work.push_back(child);
        },
        stack);
  }
  return DiamondHierarchy::FromRefined(d, N, order);
}

}  // namespace diamesh
