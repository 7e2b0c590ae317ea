#include "core/adapt/epsilon_search.h"

#include <cmath>
#include <cstdlib>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/adapt/error_refinement.h"
#include "core/adapt/interpolation_error.h"
#include "core/cubes/balance.h"

namespace diamesh {

int64_t BalancedCubeCount(const ScalarField& field, int N, double epsilon) {
  absl::StatusOr<CubeMesh> c = RefineCubesByError(field, N, epsilon);
  return c.ok() ? static_cast<int64_t>(Balance(*c, Connectivity::kEdge).cubes.size()) : -1;
}

EpsilonSearch SearchEpsilonForCubes(const ScalarField& field, int N, int64_t target,
                                    int max_evaluations) {
  EpsilonSearch best;
  const double tol = 0.01 * double(target);
  int64_t best_diff = std::numeric_limits<int64_t>::max();
  auto consider = [&](double eps, int64_t n) {
    const int64_t diff = std::abs(n - target);
    if (diff < best_diff || (diff == best_diff && eps > best.epsilon)) {
      best_diff = diff;
      best.epsilon = eps;
      best.cubes = n;
    }
  };
  Cube root;
  const double root_error = CubeError(field, N, root);
  const int64_t most = BalancedCubeCount(field, N, 0.0);
  consider(0.0, most);
  best.evaluations = 1;
  if (most <= target || root_error <= 0) {
    best.within = std::abs(most - target) <= tol;
    if (!best.within) {
      best.note = absl::StrCat("even epsilon = 0 gives only ", most, " cubes; took epsilon = 0");
    }
    return best;
  }
  consider(root_error, 1);
  if (std::abs(1 - target) <= tol) {
    best.within = true;
    return best;
  }
  // lo: a tiny positive threshold (below any non-zero error of float data
  // of this range, in practice); hi: the root's error (|C| = 1).
  double lo = root_error * 1e-9, hi = root_error;
  int64_t n_lo = BalancedCubeCount(field, N, lo), n_hi = 1;
  consider(lo, n_lo);
  ++best.evaluations;
  if (n_lo < target) {
    // Rare: refine down to 0 instead.
    lo = 0;
    n_lo = most;
  }
  while (best.evaluations < max_evaluations && std::abs(best.cubes - target) > tol) {
    const double mid = lo > 0 ? std::sqrt(lo * hi) : hi * 1e-12;
    if (!(mid > lo && mid < hi)) break;
    const int64_t n = BalancedCubeCount(field, N, mid);
    ++best.evaluations;
    consider(mid, n);
    if (n > target) {
      lo = mid;
      n_lo = n;
    } else {
      hi = mid;
      n_hi = n;
    }
  }
  best.within = std::abs(best.cubes - target) <= tol;
  if (!best.within) {
    best.note = absl::StrFormat(
        "no epsilon within 1%% of %d cubes after %d evaluations: |C| jumps from %d "
        "(eps = %.6g) to %d (eps = %.6g); took the closest, %d",
        target, best.evaluations, n_lo, lo, n_hi, hi, best.cubes);
  }
  return best;
}

}  // namespace diamesh
