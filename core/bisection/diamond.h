// Diamonds of the regular simplex bisection (RSB) hierarchy over the vertex
// grid of level K: the points with integer coordinates in [0, 2^K]^d.
//
// A diamond is identified by its central vertex c. Everything else follows
// from c alone:
//   scale s  = min over axes of the trailing zero bits of c_k (0 counts K);
//   class i  = d - #{k : bit s of c_k is set};  0 <= i < d.
// Call O the d-i "odd" axes (bit s set) and E the i others. The spine is the
// diagonal of the (d-i)-cube of side 2^(s+1) around c in the O axes whose
// endpoints c +- 2^s tau have, on every O axis, the same residue mod 2^(s+2);
// tau_k = +1 iff bit s+1 of c_k is set.
//
// Simplices. A simplex of a class-i diamond is
//   (y_0, ..., y_{d-i}, m_1, ..., m_i):
// y is a monotone path along the spine cube from c + 2^s tau to c - 2^s tau,
// one O axis per step ((d-i)! orders), and m_1, ..., m_i walk from c towards
// a sector centre, one E axis per step, each by +-2^s: m_1 is the central
// vertex of the parent whose refinement made the simplex, and m_i the centre
// of the cube of side 2^(s+1) (the sector) holding it. That gives
// (d-i)! i! 2^i simplices, and (d-i)! (i-1)! per (parent, sector) pair.
// For class 0 the d! Kuhn simplices of the cube are split among its d
// parents by the first step of the path.
//
// Orientation. With consecutive differences as columns, the path steps are
// -2^(s+1) tau_k e_k and, after subtracting them, the walk's steps are
// +-2^s e_k, so det(v_1 - v_0, ..., v_d - v_0) has the sign
//   (-1)^(d-i) * prod_{k in O} tau_k * prod_{k in E} sigma_k * sgn(pi),
// sigma the sector's side per even axis and pi the axes in the order the
// path and then the walk take them. ForEachSimplex swaps the spine's two
// ends (vertices 0 and d-i) when that sign is negative, so every simplex it
// gives is positively oriented; ForEachPathSimplex keeps the path order.
//
// Relations (interior diamonds; boundary ones lose what leaves the domain):
//   parents:  class 0: d, the corners of the cube next to c + 2^s tau;
//             class i > 0: 2i, c +- 2^s e_k for k in E (class i-1);
//   children: class i < d-1: 2(d-i), c +- 2^s e_k for k in O (class i+1);
//             class d-1: 2^d, c + 2^(s-1) sigma (class 0, scale s-1).
// The root (class 0, scale K-1) has no parents.
#ifndef DIAMESH_CORE_BISECTION_DIAMOND_H_
#define DIAMESH_CORE_BISECTION_DIAMOND_H_

#include <algorithm>
#include <bit>
#include <array>
#include <optional>
#include <utility>
#include <vector>

#include "core/grid/hypercube.h"

namespace diamesh {

// A simplex as d+1 points (entries past d unused).
using SimplexPoints = std::array<Point, kMaxDim + 1>;

class Diamond {
 public:
  // The diamond with central vertex c on the grid of level grid, or nullopt
  // if c is outside [0, 2^grid]^d or is a corner of the domain (every
  // coordinate in {0, 2^grid}), which no diamond has as its centre.
  static std::optional<Diamond> FromCentre(int d, int grid, const Point& c);

  int dim() const { return d_; }
  int grid() const { return grid_; }
  const Point& centre() const { return c_; }
  int scale() const { return s_; }
  int cls() const { return cls_; }
  // The level of the cubes of side 2^(scale+1) that hold its simplices.
  int cube_level() const { return grid_ - s_ - 1; }
  // Bit k set iff axis k is odd (belongs to O).
  unsigned odd_axes() const { return odd_; }

  std::pair<Point, Point> Spine() const;
  // Central vertices of the parents inside the domain, in the order that
  // ForEachSimplex numbers them.
  std::vector<Point> Parents() const;
  std::vector<Point> Children() const;

  // A parent's slot in [0, 2d): for class 0 its index k in Parents();
  // otherwise 2r + side when it lies at c - 2^s (side 0) or c + 2^s (side 1)
  // along the r-th even axis. It is the parent's share of the diamond
  // encoding's mask bit (diamond_encoding.h), and does not depend on which
  // parents the domain cuts off. [in] parent: one of Parents() (not checked).
  int ParentSlot(const Point& parent) const;

  // Calls f(parent) for every parent inside the domain, in Parents()'s
  // order. No allocation.
  template <typename F>
  void ForEachParent(F&& f) const;

  // Calls f(child, slot) for every child inside the domain, in Children()'s
  // order, where slot is this diamond's ParentSlot among the child's
  // parents. No allocation: the hot loops of refinement and encoding use it.
  template <typename F>
  void ForEachChild(F&& f) const;

  // Number of simplices of an interior diamond of class i in dimension d.
  static int64_t SimplexCount(int d, int i) {
    return Factorial(d - i) * Factorial(i) * (int64_t{1} << i);
  }

  // Calls f(parent, sector, simplex) for every simplex inside the domain,
  // positively oriented: its vertices are those of the file comment, with
  // the spine's ends (vertices 0 and d - cls) swapped where the path order
  // is negatively oriented. parent indexes Parents(); sector is the sector
  // cube's centre.
  template <typename F>
  void ForEachSimplex(F&& f) const {
    ForEachSimplexUntil([&](int parent, const Point& sector, const SimplexPoints& simplex) {
      f(parent, sector, simplex);
      return false;
    });
  }
  // As ForEachSimplex, in the same order, but stops as soon as f returns
  // true. Returns whether it stopped (the error scans stop at the first
  // simplex that exceeds their threshold).
  template <typename F>
  bool ForEachSimplexUntil(F&& f) const {
    return EnumerateUntil([&](int parent, const Point& sector, SimplexPoints& s, bool negative) {
      if (negative) std::swap(s[0], s[d_ - cls_]);
      return f(parent, sector, static_cast<const SimplexPoints&>(s));
    });
  }
  // As ForEachSimplex, but every simplex in the path order of the file
  // comment (y_0 = c + 2^s tau first), whatever its orientation: for walks
  // that bisect simplices along their paths.
  template <typename F>
  void ForEachPathSimplex(F&& f) const {
    EnumerateUntil([&](int parent, const Point& sector, SimplexPoints& s, bool) {
      f(parent, sector, static_cast<const SimplexPoints&>(s));
      return false;
    });
  }

  std::vector<SimplexPoints> Simplices() const;

 private:
  int d_ = 0, grid_ = 0, s_ = 0, cls_ = 0;
  unsigned odd_ = 0;
  Point c_{};
  unsigned tau_up_ = 0;  // bit k set iff tau_k = +1 (odd axes only)

  int tau(int k) const { return ((tau_up_ >> k) & 1u) ? 1 : -1; }

  bool InDomain(int64_t v) const { return v >= 0 && v <= (int64_t{1} << grid_); }
  // Calls f(parent, sector, simplex, negative) for every simplex in path
  // order, negative telling that order's orientation, until f returns true;
  // returns whether it did.
  template <typename F>
  bool EnumerateUntil(F&& f) const;
  // Emits the spine paths for fixed m_1..m_i, with parent index and sector,
  // until f returns true; returns whether it did. [in] parity: the parity of
  // the orientation sign's factors other than the odd axes' order.
  template <typename F>
  bool EmitPaths(const SimplexPoints& prefix_m, int parent, const Point& sector,
                 unsigned parity, F&& f) const;
  // The number of inversions of p[0..n), mod 2.
  static unsigned InversionParity(const int* p, int n) {
    unsigned inv = 0;
    for (int a = 0; a < n; ++a) {
      for (int b = a + 1; b < n; ++b) inv += p[a] > p[b];
    }
    return inv & 1u;
  }
};

// Inline: the refinement, closure and encoding loops call it for every
// diamond they touch.
inline std::optional<Diamond> Diamond::FromCentre(int d, int grid, const Point& c) {
  if (!IsSupportedDim(d) || grid < 1 || grid > MaxGridLevel(d)) return std::nullopt;
  const uint64_t top = uint64_t{1} << grid;
  int s = grid;
  for (int k = 0; k < d; ++k) {
    if (c[k] > top) return std::nullopt;
    const int tz = c[k] == 0 ? grid : std::countr_zero(c[k]);
    s = std::min(s, tz);
  }
  for (int k = d; k < kMaxDim; ++k) {
    if (c[k] != 0) return std::nullopt;
  }
  if (s >= grid) return std::nullopt;  // a domain corner
  unsigned odd = 0, tau_up = 0;
  for (int k = 0; k < d; ++k) {
    odd |= ((c[k] >> s) & 1u) << k;
    tau_up |= ((c[k] >> (s + 1)) & 1u) << k;
  }
  Diamond dm;
  dm.d_ = d;
  dm.grid_ = grid;
  dm.s_ = s;
  dm.cls_ = d - std::popcount(odd);
  dm.odd_ = odd;
  dm.tau_up_ = tau_up & odd;
  dm.c_ = c;
  return dm;
}

template <typename F>
void Diamond::ForEachParent(F&& f) const {
  const int64_t h = int64_t{1} << s_;
  if (cls_ == 0) {
    if (s_ == grid_ - 1) return;  // the root
    for (int k = 0; k < d_; ++k) {
      Point p = c_;
      for (int j = 0; j < d_; ++j) {
        const int64_t t = j == k ? -tau(j) : tau(j);
        p[j] = static_cast<uint32_t>(c_[j] + h * t);
      }
      f(static_cast<const Point&>(p));
    }
    return;
  }
  for (int k = 0; k < d_; ++k) {
    if ((odd_ >> k) & 1u) continue;
    for (int side = 0; side < 2; ++side) {
      const int64_t v = int64_t{c_[k]} + (side ? h : -h);
      if (!InDomain(v)) continue;
      Point p = c_;
      p[k] = static_cast<uint32_t>(v);
      f(static_cast<const Point&>(p));
    }
  }
}

template <typename F>
void Diamond::ForEachChild(F&& f) const {
  const int d = d_;
  const int64_t h = int64_t{1} << s_;
  if (cls_ == d - 1) {
    if (s_ == 0) return;  // finest scale
    const int64_t q = h / 2;
    for (unsigned sg = 0; sg < (1u << d); ++sg) {
      Point p = c_;
      bool inside = true;
      int slot = 0;
      for (int k = 0; k < d; ++k) {
        const bool up = (sg >> k) & 1u;
        const int64_t v = int64_t{c_[k]} + (up ? q : -q);
        inside = inside && InDomain(v);
        p[k] = static_cast<uint32_t>(v);
        // The child cube's tau_k is + iff bit s of p_k is set; this
        // diamond is its parent k for the one axis k on which it lies
        // against tau_k (ParentSlot's class-0 rule).
        const bool tau_up = (p[k] >> s_) & 1u;
        if (up == tau_up) slot = k;
      }
      if (inside) f(static_cast<const Point&>(p), slot);
    }
    return;
  }
  for (int k = 0; k < d; ++k) {
    if (!((odd_ >> k) & 1u)) continue;
    // Axis k becomes even in the child; r counts the even axes below it.
    const int r = std::popcount(~odd_ & ((1u << k) - 1));
    for (int side = 0; side < 2; ++side) {
      const int64_t v = int64_t{c_[k]} + (side ? h : -h);
      if (!InDomain(v)) continue;
      Point p = c_;
      p[k] = static_cast<uint32_t>(v);
      f(static_cast<const Point&>(p), 2 * r + (side ? 0 : 1));
    }
  }
}

template <typename F>
bool Diamond::EmitPaths(const SimplexPoints& m, int parent, const Point& sector,
                        unsigned parity, F&& f) const {
  const int d = d_;
  const int i = cls_;
  const int64_t h = int64_t{1} << s_;
  int axes[kMaxDim];
  int n = 0;
  for (int k = 0; k < d; ++k) {
    if ((odd_ >> k) & 1u) axes[n++] = k;
  }
  // All orders of the odd axes (lexicographic permutations of axes).
  do {
    SimplexPoints s{};
    Point y = c_;
    for (int k = 0; k < n; ++k) {
      y[axes[k]] = static_cast<uint32_t>(c_[axes[k]] + h * tau(axes[k]));
    }
    s[0] = y;
    for (int step = 0; step < n; ++step) {
      const int k = axes[step];
      y[k] = static_cast<uint32_t>(c_[k] - h * tau(k));
      s[step + 1] = y;
    }
    for (int j = 0; j < i; ++j) s[n + 1 + j] = m[j];
    if (f(parent, sector, s, ((parity ^ InversionParity(axes, n)) & 1u) != 0)) return true;
  } while (std::next_permutation(axes, axes + n));
  return false;
}

template <typename F>
bool Diamond::EnumerateUntil(F&& f) const {
  const int d = d_;
  const int i = cls_;
  const int64_t h = int64_t{1} << s_;
  // The sign's factors fixed by the diamond: (-1)^(d-i), the odd axes' tau,
  // and the pairs (odd axis, even axis) that pi takes out of order.
  unsigned base = static_cast<unsigned>(d - i);
  for (int k = 0; k < d; ++k) {
    if (!((odd_ >> k) & 1u)) continue;
    base += !((tau_up_ >> k) & 1u);
    base += static_cast<unsigned>(std::popcount(~odd_ & ((1u << k) - 1)));
  }
  if (i == 0) {
    // Kuhn simplices, grouped by the axis of the first step from
    // c + 2^s tau, which is the parent that made them.
    const Point sector = c_;
    int axes[kMaxDim];
    for (int k = 0; k < d; ++k) axes[k] = k;
    const bool root = s_ == grid_ - 1;
    do {
      SimplexPoints s{};
      Point y = c_;
      for (int k = 0; k < d; ++k) y[k] = static_cast<uint32_t>(c_[k] + h * tau(k));
      s[0] = y;
      for (int step = 0; step < d; ++step) {
        const int k = axes[step];
        y[k] = static_cast<uint32_t>(c_[k] - h * tau(k));
        s[step + 1] = y;
      }
      if (f(root ? -1 : axes[0], sector, s, ((base ^ InversionParity(axes, d)) & 1u) != 0)) {
        return true;
      }
    } while (std::next_permutation(axes, axes + d));
    return false;
  }
  int even[kMaxDim];
  int ne = 0;
  for (int k = 0; k < d; ++k) {
    if (!((odd_ >> k) & 1u)) even[ne++] = k;
  }
  // Parents are numbered as in Parents(): for each even axis in order, the
  // lower one then the upper one, skipping those outside the domain.
  int parent_index[kMaxDim][2];
  int np = 0;
  for (int e = 0; e < ne; ++e) {
    for (int side = 0; side < 2; ++side) {
      const int64_t v = int64_t{c_[even[e]]} + (side ? h : -h);
      parent_index[e][side] = InDomain(v) ? np++ : -1;
    }
  }
  // Each sector: a sign per even axis; each order of the even axes gives the
  // walk m_1..m_i.
  for (unsigned signs = 0; signs < (1u << ne); ++signs) {
    Point sector = c_;
    bool inside = true;
    for (int e = 0; e < ne; ++e) {
      const int64_t v = int64_t{c_[even[e]]} + (((signs >> e) & 1u) ? h : -h);
      if (!InDomain(v)) inside = false;
      sector[even[e]] = static_cast<uint32_t>(v);
    }
    if (!inside) continue;
    // sigma_k = -1 on the even axes where the sector lies below c.
    const unsigned sector_parity =
        base + static_cast<unsigned>(ne - std::popcount(signs));
    int order[kMaxDim];
    for (int e = 0; e < ne; ++e) order[e] = e;
    do {
      SimplexPoints m{};
      Point p = c_;
      for (int j = 0; j < i; ++j) {
        const int e = order[j];
        p[even[e]] = sector[even[e]];
        m[j] = p;
      }
      const int first = order[0];
      // pi's even part is the even axes in walk order; they are increasing
      // in e, so its inversions are order's.
      if (EmitPaths(m, parent_index[first][(signs >> first) & 1u], sector,
                    sector_parity ^ InversionParity(order, ne), f)) {
        return true;
      }
    } while (std::next_permutation(order, order + ne));
  }
  return false;
}

}  // namespace diamesh

#endif  // DIAMESH_CORE_BISECTION_DIAMOND_H_
