#include "core/diamond.h"

#include <bit>

namespace diamesh {

std::optional<Diamond> Diamond::FromCentre(int d, int grid, const Point& c) {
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
  Diamond dm;
  dm.d_ = d;
  dm.grid_ = grid;
  dm.s_ = s;
  dm.c_ = c;
  int odd = 0;
  for (int k = 0; k < d; ++k) {
    if ((c[k] >> s) & 1u) {
      dm.odd_ |= 1u << k;
      ++odd;
      dm.tau_[k] = ((c[k] >> (s + 1)) & 1u) ? 1 : -1;
    }
  }
  dm.cls_ = d - odd;
  return dm;
}

std::pair<Point, Point> Diamond::Spine() const {
  const int64_t h = int64_t{1} << s_;
  Point a = c_, b = c_;
  for (int k = 0; k < d_; ++k) {
    if ((odd_ >> k) & 1u) {
      a[k] = static_cast<uint32_t>(c_[k] + h * tau_[k]);
      b[k] = static_cast<uint32_t>(c_[k] - h * tau_[k]);
    }
  }
  return {a, b};
}

std::vector<Point> Diamond::Parents() const {
  std::vector<Point> out;
  const int64_t h = int64_t{1} << s_;
  if (cls_ == 0) {
    if (s_ == grid_ - 1) return out;  // the root
    for (int k = 0; k < d_; ++k) {
      Point p = c_;
      for (int j = 0; j < d_; ++j) {
        const int64_t t = j == k ? -tau_[j] : tau_[j];
        p[j] = static_cast<uint32_t>(c_[j] + h * t);
      }
      out.push_back(p);
    }
    return out;
  }
  for (int k = 0; k < d_; ++k) {
    if ((odd_ >> k) & 1u) continue;
    for (int side = 0; side < 2; ++side) {
      const int64_t v = int64_t{c_[k]} + (side ? h : -h);
      if (!InDomain(v)) continue;
      Point p = c_;
      p[k] = static_cast<uint32_t>(v);
      out.push_back(p);
    }
  }
  return out;
}

std::vector<Point> Diamond::Children() const {
  std::vector<Point> out;
  ForEachChild([&](const Point& p, int) { out.push_back(p); });
  return out;
}

int Diamond::ParentSlot(const Point& parent) const {
  if (cls_ == 0) {
    // Parents()[k] steps against tau on axis k and with tau on the others.
    for (int k = 0; k < d_; ++k) {
      if ((parent[k] > c_[k]) != (tau_[k] > 0)) return k;
    }
    return 0;
  }
  for (int k = 0; k < d_; ++k) {
    if (parent[k] != c_[k]) {
      return 2 * std::popcount(~odd_ & ((1u << k) - 1)) + (parent[k] > c_[k] ? 1 : 0);
    }
  }
  return 0;
}

std::vector<SimplexPoints> Diamond::Simplices() const {
  std::vector<SimplexPoints> out;
  ForEachSimplex([&](int, const Point&, const SimplexPoints& s) { out.push_back(s); });
  return out;
}

}  // namespace diamesh
