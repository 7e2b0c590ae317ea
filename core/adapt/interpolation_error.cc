#include "core/adapt/interpolation_error.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

namespace diamesh {
namespace {

// The cube's geometry on the field grid: origin, side, diagonal start.
struct CubeFrame {
  int d;
  int64_t h;
  int64_t o[kMaxDim];
  bool up[kMaxDim];  // the diagonal starts at the upper side of axis k
  double F[1 << kMaxDim];  // F[m]: the corner reached from a along mask m
};

CubeFrame MakeFrame(const ScalarField& f, int N, const Cube& cube) {
  CubeFrame fr;
  fr.d = f.dim;
  fr.h = int64_t{1} << (N - cube.level);
  for (int k = 0; k < fr.d; ++k) {
    fr.o[k] = int64_t{cube.pos[k]} * fr.h;
    fr.up[k] = (cube.pos[k] & 1u) != 0;
  }
  // F[m] = values[a + sum over k in m of (upper at a ? -h : h) * stride_k].
  int64_t base = 0, step[kMaxDim];
  int64_t stride = 1;
  for (int k = 0; k < fr.d; ++k) {
    base += (fr.o[k] + (fr.up[k] ? fr.h : 0)) * stride;
    step[k] = (fr.up[k] ? -fr.h : fr.h) * stride;
    stride *= f.size[k];
  }
  int64_t index[1 << kMaxDim];
  index[0] = base;
  fr.F[0] = f.values[base];
  for (unsigned m = 1; m < (1u << fr.d); ++m) {
    const int k = std::countr_zero(m);
    index[m] = index[m & (m - 1)] + step[k];
    fr.F[m] = f.values[index[m]];
  }
  return fr;
}

// floor(a / b) and ceil(a / b) for b > 0.
int64_t FloorDiv(int64_t a, int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }
int64_t CeilDiv(int64_t a, int64_t b) { return a >= 0 ? (a + b - 1) / b : -((-a) / b); }

// Determinant of the n x n block of m on the given rows and columns
// (Laplace expansion; n is a template parameter so that it unrolls).
template <int n>
int64_t Det(const int64_t m[kMaxDim][kMaxDim], const int* rows, const int* cols) {
  if constexpr (n == 0) {
    return 1;
  } else if constexpr (n == 1) {
    return m[rows[0]][cols[0]];
  } else if constexpr (n == 2) {
    return m[rows[0]][cols[0]] * m[rows[1]][cols[1]] -
           m[rows[0]][cols[1]] * m[rows[1]][cols[0]];
  } else {
    int64_t det = 0;
    int sub[kMaxDim];
    for (int j = 0; j < n; ++j) {
      const int64_t a = m[rows[0]][cols[j]];
      if (a == 0) continue;
      int t = 0;
      for (int c = 0; c < n; ++c) {
        if (c != j) sub[t++] = cols[c];
      }
      const int64_t minor = Det<n - 1>(m, rows + 1, sub);
      det += (j % 2 == 0 ? a : -a) * minor;
    }
    return det;
  }
}

// Rows of at most this many samples are scanned point by point with exact
// integer membership tests; longer rows find their interval inside the
// simplex by division. Most simplices of a refined hierarchy are at the
// finest scales, where rows span 1 to 5 samples and the d divisions per
// row would cost more than the samples.
constexpr int64_t kShortRow = 8;

// The error over the lattice points of one simplex (vertices s[0..d]).
// [in] unit: the diamond's half side 2^scale; the edge vectors are
// multiples of it.
template <int d>
double SimplexErrorD(const ScalarField& f, const SimplexPoints& s, int64_t unit,
                     double stop_above) {
  // Edge matrix in units: M[k][j] = (s[j+1]_k - s[0]_k) / unit.
  int64_t M[kMaxDim][kMaxDim];
  for (int k = 0; k < d; ++k) {
    for (int j = 0; j < d; ++j) {
      M[k][j] = (int64_t{s[j + 1][k]} - int64_t{s[0][k]}) / unit;
    }
  }
  constexpr int all[kMaxDim] = {0, 1, 2, 3, 4, 5};
  int64_t D = Det<d>(M, all, all);
  if (D == 0) return 0;  // degenerate: no interior (cannot happen for RSB)
  // adj[j][k] = (-1)^(j+k) det(M without row k and column j).
  int64_t adj[kMaxDim][kMaxDim];
  for (int j = 0; j < d; ++j) {
    for (int k = 0; k < d; ++k) {
      int rows[kMaxDim], cols[kMaxDim];
      int nr = 0, nc = 0;
      for (int r = 0; r < d; ++r) {
        if (r != k) rows[nr++] = r;
      }
      for (int c = 0; c < d; ++c) {
        if (c != j) cols[nc++] = c;
      }
      const int64_t minor = Det<d - 1>(M, rows, cols);
      adj[j][k] = ((j + k) % 2 == 0) ? minor : -minor;
    }
  }
  if (D < 0) {
    D = -D;
    for (int j = 0; j < d; ++j) {
      for (int k = 0; k < d; ++k) adj[j][k] = -adj[j][k];
    }
  }
  // Lambda_j(p) = sum_k adj[j][k] (p_k - s0_k) = D * unit * lambda_j.
  const int64_t full = D * unit;
  const double F0 = f.at(s[0]);
  double G[kMaxDim] = {};  // gradient of g per sample step
  for (int j = 0; j < d; ++j) {
    const double dF = double{f.at(s[j + 1])} - F0;
    for (int k = 0; k < d; ++k) G[k] += adj[j][k] * dF;
  }
  for (int k = 0; k < d; ++k) G[k] /= static_cast<double>(full);
  int64_t lo[kMaxDim], hi[kMaxDim], s0[kMaxDim];
  for (int k = 0; k < d; ++k) {
    s0[k] = s[0][k];
    lo[k] = hi[k] = s0[k];
    for (int j = 1; j <= d; ++j) {
      lo[k] = std::min<int64_t>(lo[k], s[j][k]);
      hi[k] = std::max<int64_t>(hi[k], s[j][k]);
    }
  }
  int64_t stride[kMaxDim];
  for (int k = 0; k < d; ++k) stride[k] = f.Stride(k);
  int64_t adj_sum0 = 0;  // slope of sum_j Lambda_j along x
  for (int j = 0; j < d; ++j) adj_sum0 += adj[j][0];
  const int64_t len = hi[0] - lo[0];
  const float* values = f.values.data();
  double err = 0;
  int64_t p[kMaxDim];
  for (int k = 0; k < d; ++k) p[k] = lo[k];
  // base[j]: Lambda_j at (lo_0, p_1, ..., p_{d-1}), updated as p moves.
  int64_t base[kMaxDim];
  for (int j = 0; j < d; ++j) {
    base[j] = 0;
    for (int k = 0; k < d; ++k) base[j] += adj[j][k] * (lo[k] - s0[k]);
  }
  for (;;) {
    int64_t sum = 0;
    for (int j = 0; j < d; ++j) sum += base[j];
    double g0 = F0;
    for (int k = 1; k < d; ++k) g0 += G[k] * (p[k] - s0[k]);
    g0 += G[0] * (lo[0] - s0[0]);
    int64_t row = lo[0] * stride[0];
    for (int k = 1; k < d; ++k) row += p[k] * stride[k];
    const float* v = values + row;
    // The next row (one step along axis 1) is a different cache line, and
    // large fields miss it: start loading it while this row is scanned.
    if (p[1] < hi[1]) __builtin_prefetch(v + stride[1]);
    if (len <= kShortRow) {
      for (int64_t t = 0; t <= len; ++t) {
        bool inside = sum + adj_sum0 * t <= full;
        for (int j = 0; j < d; ++j) inside = inside && base[j] + adj[j][0] * t >= 0;
        if (!inside) continue;
        const double e = std::abs(double{v[t]} - (g0 + G[0] * t));
        if (e > err) {
          err = e;
          if (err > stop_above) return err;
        }
      }
    } else {
      // The interval of x inside: base_j + a_j t >= 0 and sum + adj_sum0 t <= full.
      int64_t tmin = 0, tmax = len;
      for (int j = 0; j < d && tmin <= tmax; ++j) {
        const int64_t a = adj[j][0];
        if (a > 0) {
          tmin = std::max(tmin, CeilDiv(-base[j], a));
        } else if (a < 0) {
          tmax = std::min(tmax, FloorDiv(base[j], -a));
        } else if (base[j] < 0) {
          tmax = -1;
        }
      }
      if (adj_sum0 > 0) {
        tmax = std::min(tmax, FloorDiv(full - sum, adj_sum0));
      } else if (adj_sum0 < 0) {
        tmin = std::max(tmin, CeilDiv(sum - full, -adj_sum0));
      } else if (sum > full) {
        tmax = -1;
      }
      for (int64_t t = tmin; t <= tmax; ++t) {
        const double e = std::abs(double{v[t]} - (g0 + G[0] * t));
        if (e > err) {
          err = e;
          if (err > stop_above) return err;
        }
      }
    }
    int k = 1;
    while (k < d && p[k] == hi[k]) {
      for (int j = 0; j < d; ++j) base[j] -= adj[j][k] * (hi[k] - lo[k]);
      p[k] = lo[k];
      ++k;
    }
    if (k == d) break;
    ++p[k];
    for (int j = 0; j < d; ++j) base[j] += adj[j][k];
  }
  return err;
}

double SimplexError(const ScalarField& f, const SimplexPoints& s, int64_t unit,
                    double stop_above) {
  switch (f.dim) {
    case 2: return SimplexErrorD<2>(f, s, unit, stop_above);
    case 3: return SimplexErrorD<3>(f, s, unit, stop_above);
    case 4: return SimplexErrorD<4>(f, s, unit, stop_above);
    case 5: return SimplexErrorD<5>(f, s, unit, stop_above);
    case 6: return SimplexErrorD<6>(f, s, unit, stop_above);
  }
  return 0;
}

}  // namespace

double CubeInterpolate(const ScalarField& field, int N, const Cube& cube,
                       const Point& p) {
  const CubeFrame fr = MakeFrame(field, N, cube);
  const int d = fr.d;
  int64_t u[kMaxDim];
  int axis[kMaxDim];
  for (int k = 0; k < d; ++k) {
    const int64_t t = int64_t{p[k]} - fr.o[k];
    u[k] = fr.up[k] ? fr.h - t : t;
    axis[k] = k;
  }
  std::stable_sort(axis, axis + d, [&](int a, int b) { return u[a] > u[b]; });
  double g = fr.F[0] * fr.h;
  unsigned m = 0;
  for (int j = 0; j < d; ++j) {
    const unsigned next = m | (1u << axis[j]);
    g += u[axis[j]] * (fr.F[next] - fr.F[m]);
    m = next;
  }
  return g / fr.h;
}

namespace {

// CubeError for a compile-time dimension (the loops over axes unroll).
template <int d>
double CubeErrorD(const ScalarField& field, int N, const Cube& cube, double stop_above) {
  const CubeFrame fr = MakeFrame(field, N, cube);
  const int64_t h = fr.h;
  const double inv_h = 1.0 / static_cast<double>(h);
  int64_t stride[kMaxDim];
  for (int k = 0; k < d; ++k) stride[k] = field.Stride(k);
  const float* values = field.values.data();
  const int64_t x_step = fr.up[0] ? -1 : 1;  // index step per unit of u_0
  const int64_t x_start = fr.o[0] + (fr.up[0] ? h : 0);
  double err = 0;
  int64_t t[kMaxDim] = {};  // offsets in [0, h] of axes 1..d-1 on this row
  // Per row: the other axes' u sorted descending (w[1..d-1], ax[1..d-1]).
  int64_t w[kMaxDim + 1];
  int ax[kMaxDim + 1];
  double A[kMaxDim], B[kMaxDim], P[kMaxDim], S[kMaxDim];
  unsigned Mk[kMaxDim];
  for (;;) {
    int n = 0;
    for (int k = 1; k < d; ++k) {
      const int64_t u = fr.up[k] ? h - t[k] : t[k];
      int j = ++n;
      while (j > 1 && w[j - 1] < u) {
        w[j] = w[j - 1];
        ax[j] = ax[j - 1];
        --j;
      }
      w[j] = u;
      ax[j] = k;
    }
    // Mk[r]: the mask after the first r of the other axes.
    Mk[0] = 0;
    for (int r = 1; r < d; ++r) Mk[r] = Mk[r - 1] | (1u << ax[r]);
    P[0] = 0;
    for (int r = 1; r < d; ++r) P[r] = P[r - 1] + w[r] * (fr.F[Mk[r]] - fr.F[Mk[r - 1]]);
    S[d - 1] = 0;
    for (int r = d - 2; r >= 0; --r) {
      S[r] = S[r + 1] + w[r + 1] * (fr.F[Mk[r + 1] | 1u] - fr.F[Mk[r] | 1u]);
    }
    for (int r = 0; r < d; ++r) {
      A[r] = fr.F[0] * h + P[r] + S[r];
      B[r] = fr.F[Mk[r] | 1u] - fr.F[Mk[r]];
    }
    int64_t row = x_start * stride[0];
    for (int k = 1; k < d; ++k) row += (fr.o[k] + t[k]) * stride[k];
    // u_0 < w[r] (and >= w[r+1]) puts axis 0 after the first r others:
    // g = (A[r] + B[r] u_0) / h there (h is a power of two: exact scaling).
    const float* v = values + row;
    int64_t u0 = 0;
    for (int r = d - 1; r >= 0; --r) {
      const int64_t last = r > 0 ? w[r] - 1 : h;
      const double a = A[r] * inv_h, b = B[r] * inv_h;
      for (; u0 <= last; ++u0) {
        const double e = std::abs(double{v[x_step * u0]} - (a + b * static_cast<double>(u0)));
        err = std::max(err, e);
      }
    }
    if (err > stop_above) return err;
    int k = 1;
    while (k < d && ++t[k] > h) t[k++] = 0;
    if (k == d) break;
  }
  return err;
}

}  // namespace

double CubeError(const ScalarField& field, int N, const Cube& cube, double stop_above) {
  if (cube.level >= N) return 0;
  switch (field.dim) {
    case 2: return CubeErrorD<2>(field, N, cube, stop_above);
    case 3: return CubeErrorD<3>(field, N, cube, stop_above);
    case 4: return CubeErrorD<4>(field, N, cube, stop_above);
    case 5: return CubeErrorD<5>(field, N, cube, stop_above);
    case 6: return CubeErrorD<6>(field, N, cube, stop_above);
  }
  return 0;
}

double DiamondError(const ScalarField& field, int N, const Diamond& diamond,
                    double stop_above) {
  if (diamond.grid() == N + 1) {
    // Its only samples are vertices (g = f there), or it is the grid-N
    // diamond at half its coordinates (see the header).
    if (diamond.scale() == 0) return 0;
    Point half{};
    for (int k = 0; k < field.dim; ++k) half[k] = diamond.centre()[k] >> 1;
    return DiamondError(field, N, *Diamond::FromCentre(field.dim, N, half), stop_above);
  }
  const int s = diamond.scale();
  const int64_t unit = int64_t{1} << s;
  if (diamond.cls() == 0) {
    Cube cube;
    cube.level = N - s - 1;
    for (int k = 0; k < field.dim; ++k) {
      cube.pos[k] = static_cast<uint32_t>((int64_t{diamond.centre()[k]} - unit) >> (s + 1));
    }
    return CubeError(field, N, cube, stop_above);
  }
  double err = 0;
  diamond.ForEachSimplexUntil([&](int, const Point&, const SimplexPoints& simplex) {
    err = std::max(err, SimplexError(field, simplex, unit, stop_above));
    return err > stop_above;
  });
  return err;
}

}  // namespace diamesh
