#include "core/adapt/error_refinement.h"

#include "absl/strings/str_cat.h"
#include "core/adapt/interpolation_error.h"
#include "core/field/grid_sampling.h"
#include "core/grid/grid_bits.h"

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
  const int K = N + 1;  // the hierarchy's grid: the samples are its even points
  if (K > MaxGridLevel(d)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "Sigma_d of a level-", N, " field needs the vertex grid of level ", K,
        ", above the limit of ", MaxGridLevel(d), " for dim ", d));
  }
  const absl::StatusOr<DiamondHierarchy> empty = DiamondHierarchy::Create(d, K);
  if (!empty.ok()) return empty.status();
  // Every diamond refined or tested here is centred at a sample (an even
  // point of grid K), so bitmaps over the field's own grid (1/32 of the
  // field's size), indexed by the halved centre, hold them: a hash set of
  // the refined diamonds missed the cache on every probe once the hierarchy
  // outgrew it.
  GridBits refined(d, N);
  // A leaf is pushed once per refined parent (up to 2d times), and its
  // error does not change: remember the ones found within epsilon.
  GridBits within(d, N);
  auto half = [d](const Point& c) {
    Point h{};
    for (int k = 0; k < d; ++k) h[k] = c[k] >> 1;
    return h;
  };
  std::vector<Point> order;  // refined centres, parents first
  std::vector<Point> work{empty->Root()};
  std::vector<std::pair<Point, bool>> stack;
  const absl::Status st = RefineLeavesWhile(
      d, K, work,
      [&](const Point& c) {
        const Point hc = half(c);
        return refined.Test(hc) || within.Test(hc);
      },
      [&](const Diamond& dm) {
        // Scale 0: a level-N cell (class 0; the only scale-0 leaves, since
        // nothing of scale 0 is refined). Its centre is no sample and its
        // error is 0: the end of the field's resolution.
        if (dm.scale() == 0) return false;
        if (DiamondError(field, N, dm, epsilon) > epsilon) return true;
        within.Set(half(dm.centre()));
        return false;
      },
      // Refine c with its closure (its ancestors have larger scales, so
      // they are centred at samples too).
      [&](const Point& c, const auto& on_refined) {
        RefineWithClosure(
            d, K, c, [&](const Point& p) { return refined.Test(half(p)); },
            [&](const Diamond& p) {
              refined.Set(half(p.centre()));
              order.push_back(p.centre());
              on_refined(p);
            },
            stack);
        return absl::OkStatus();
      });
  if (!st.ok()) return st;
  return DiamondHierarchy::FromRefined(d, K, order);
}

absl::StatusOr<DiamondHierarchy> LevelOfDetail(const DiamondHierarchy& full,
                                               const ScalarField& field, int N, double epsilon,
                                               const std::function<absl::Status()>& interrupt) {
  const int d = full.dim();
  absl::StatusOr<DiamondHierarchy> lod = DiamondHierarchy::Create(d, full.grid());
  if (!lod.ok()) return lod.status();
  // Every refined diamond of full is a candidate from the start, each
  // tested once: the children of what is refined are not queued again (the
  // closure of the selected set does not depend on the order).
  std::vector<Point> work = full.RefinedCentres();
  size_t tested = 0;
  absl::Status interrupted;
  const absl::Status st = RefineLeavesWhile(
      d, full.grid(), work, [&](const Point& c) { return lod->IsRefined(c); },
      [&](const Diamond& dm) {
        if (interrupt && (++tested & 255) == 0) {
          interrupted = interrupt();
          if (!interrupted.ok()) {
            work.clear();  // ends the loop
            return false;
          }
        }
        return DiamondError(field, N, dm, epsilon) > epsilon;
      },
      [&](const Point& c, const auto&) { return lod->Refine(c).status(); });
  if (!st.ok()) return st;
  if (!interrupted.ok()) return interrupted;
  return lod;
}

}  // namespace diamesh
