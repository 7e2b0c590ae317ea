#include "core/bisection/diamond.h"

#include <bit>

namespace diamesh {

std::pair<Point, Point> Diamond::Spine() const {
  const int64_t h = int64_t{1} << s_;
  Point a = c_, b = c_;
  for (int k = 0; k < d_; ++k) {
    if ((odd_ >> k) & 1u) {
      a[k] = static_cast<uint32_t>(c_[k] + h * tau(k));
      b[k] = static_cast<uint32_t>(c_[k] - h * tau(k));
    }
  }
  return {a, b};
}

std::vector<Point> Diamond::Parents() const {
  std::vector<Point> out;
  ForEachParent([&](const Point& p) { out.push_back(p); });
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
      if ((parent[k] > c_[k]) != (tau(k) > 0)) return k;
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
