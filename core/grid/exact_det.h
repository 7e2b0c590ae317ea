// The exact determinant of a small integer matrix on the vertex grid: the
// one mechanism behind the validators' simplex volumes (validate.h) and the
// commit check (delta_check.h).
#ifndef DIAMESH_CORE_GRID_EXACT_DET_H_
#define DIAMESH_CORE_GRID_EXACT_DET_H_

#include <array>
#include <bit>
#include <cstdint>

#include "core/grid/hypercube.h"

namespace diamesh {

// Rows of edge vectors (differences of grid points), n x n in the corner.
using GridMatrix = std::array<std::array<int64_t, kMaxDim>, kMaxDim>;

// The determinant of the n x n matrix a (n <= d <= kMaxDim, entries at most
// 2^grid in magnitude, grid <= MaxGridLevel(d)), by expansion along the rows
// over column subsets: O(n 2^n) products, every intermediate value a minor
// of a. A minor of k < n rows is at most k^(k/2) 2^(k grid) (Hadamard),
// below 2^51 for every supported (d, grid) (5^2.5 2^45 in 6D), and the
// partial sums of its expansion stay below 2^53, so those are int64; only the
// last row's products need __int128 (d! 2^(d grid) < 2^72). No division,
// unlike fraction-free elimination: it runs on every simplex of every commit
// and of every validated mesh.
inline __int128 ExactDet(int n, const GridMatrix& a) {
  std::array<int64_t, 1u << kMaxDim> minor{};
  minor[0] = 1;
  const unsigned full = (1u << n) - 1;
  for (unsigned mask = 1; mask < full; ++mask) {
    const int row = std::popcount(mask) - 1;
    // Laplace along row `row` over the columns in mask, in increasing order:
    // the t-th gets the sign (-1)^(row + t).
    int64_t sum = 0;
    int t = 0;
    for (int c = 0; c < n; ++c) {
      if (!((mask >> c) & 1u)) continue;
      const int64_t term = a[row][c] * minor[mask & ~(1u << c)];
      sum += ((row + t) & 1) ? -term : term;
      ++t;
    }
    minor[mask] = sum;
  }
  __int128 det = 0;
  for (int c = 0, t = 0; c < n; ++c, ++t) {
    const __int128 term = static_cast<__int128>(a[n - 1][c]) * minor[full & ~(1u << c)];
    det += ((n - 1 + t) & 1) ? -term : term;
  }
  return det;
}

}  // namespace diamesh

#endif  // DIAMESH_CORE_GRID_EXACT_DET_H_
