#include "core/bisection/cube_template.h"

#include <bit>
#include <map>
#include <memory>
#include <mutex>

#include "core/bisection/diamond.h"

namespace diamesh {
namespace {

// Builds the table from the diamonds of the canonical cube: the level-1
// cube at the origin of the grid of level 2, centre (1, ..., 1), s = 0.
std::unique_ptr<CubeTemplate> BuildTemplate(int d) {
  auto t = std::make_unique<CubeTemplate>();
  t->dim = d;
  int n = 1;
  for (int k = 0; k < d; ++k) n *= 3;
  t->num_points = n;
  t->words = (n + 63) / 64;
  t->rho.resize(n);
  auto index_of = [&](const Point& p) {  // p on the grid of level 2
    int idx = 0, mul = 1;
    for (int k = 0; k < d; ++k) {
      idx += static_cast<int>(p[k]) * mul;
      mul *= 3;
    }
    return idx;
  };
  for (int idx = 0; idx < n; ++idx) {
    int rest = idx;
    for (int k = 0; k < d; ++k) {
      t->rho[idx][k] = static_cast<int8_t>(rest % 3 - 1);
      rest /= 3;
    }
  }
  Point centre{};
  for (int k = 0; k < d; ++k) centre[k] = 1;
  t->centre = index_of(centre);

  auto zeros_of = [&](int idx) {
    unsigned z = 0;
    for (int k = 0; k < d; ++k) {
      if (t->rho[idx][k] == 0) z |= 1u << k;
    }
    return z;
  };
  // Face F contains edge e iff F's axes include e's axis and they agree on
  // every axis where F is not free.
  for (int e = 0; e < n; ++e) {
    if (std::popcount(zeros_of(e)) != 1) continue;
    t->edges.push_back(e);
    LocalSet set;
    for (int f = 0; f < n; ++f) {
      const unsigned zf = zeros_of(f);
      if ((zf & zeros_of(e)) == 0) continue;
      bool agrees = true;
      for (int k = 0; k < d; ++k) {
        if (!((zf >> k) & 1u) && t->rho[f][k] != t->rho[e][k]) agrees = false;
      }
      if (agrees) set.set(f);
    }
    t->faces_containing_edge.push_back(set);
  }

  for (int k = 1; k <= d; ++k) {
    LocalSet mask;
    for (int f = 0; f < n; ++f) {
      if (std::popcount(zeros_of(f)) == k) mask.set(f);
    }
    t->weight_masks.push_back(mask);
    t->weights.push_back(Factorial(d - k) * Factorial(k));
  }

  auto add_group = [&](int face, int parent, int cls,
                       const std::vector<SimplexPoints>& simplices) {
    CubeTemplate::Group g{face, parent, cls,
                          static_cast<uint32_t>(t->points.size() / (d + 1)),
                          static_cast<uint32_t>(simplices.size())};
    for (const SimplexPoints& s : simplices) {
      for (int v = 0; v <= d; ++v) t->points.push_back(static_cast<uint16_t>(index_of(s[v])));
      for (int v = 0; v <= d; ++v) {
        const int from = v == 0 ? d - cls : (v == d - cls ? 0 : v);
        t->mirrored_points.push_back(static_cast<uint16_t>(index_of(s[from])));
      }
    }
    return g;
  };

  for (int f = 0; f < n; ++f) {
    if (zeros_of(f) == 0) continue;  // a corner, not a face centre
    Point c{};
    for (int k = 0; k < d; ++k) c[k] = static_cast<uint32_t>(t->rho[f][k] + 1);
    const Diamond dm = *Diamond::FromCentre(d, 2, c);
    const std::vector<Point> parents = dm.Parents();
    std::map<int, std::vector<SimplexPoints>> by_parent;
    dm.ForEachSimplex([&](int parent, const Point& sector, const SimplexPoints& s) {
      if (sector != centre) return;  // another cube's part of the diamond
      by_parent[dm.cls() == 0 ? -1 : index_of(parents[parent])].push_back(s);
    });
    for (const auto& [parent, simplices] : by_parent) {
      CubeTemplate::Group g = add_group(f, parent, dm.cls(), simplices);
      if (f == t->centre) {
        t->kuhn = g;
      } else {
        t->groups.push_back(g);
      }
    }
  }
  // A refined edge's diamond has children at the next finer scale: the two
  // 0-diamonds of the half-size cubes of h along the edge. Each gets (d-1)!
  // Kuhn simplices from the edge; the children are never refined inside h.
  // Found on the grid of level 3, where h has centre (2, ..., 2).
  for (int e : t->edges) {
    Point c{};
    for (int k = 0; k < d; ++k) c[k] = static_cast<uint32_t>(2 * (t->rho[e][k] + 1));
    const Diamond edge = *Diamond::FromCentre(d, 3, c);
    for (const Point& child_centre : edge.Children()) {
      bool in_h = true;
      for (int k = 0; k < d; ++k) in_h = in_h && child_centre[k] <= 4;
      if (!in_h) continue;
      const Diamond child = *Diamond::FromCentre(d, 3, child_centre);
      const std::vector<Point> parents = child.Parents();
      std::vector<SimplexPoints> simplices;
      child.ForEachSimplex([&](int parent, const Point&, const SimplexPoints& s) {
        if (parents[parent] != c) return;
        SimplexPoints half{};
        for (int v = 0; v <= d; ++v) {
          for (int k = 0; k < d; ++k) half[v][k] = s[v][k] / 2;
        }
        simplices.push_back(half);
      });
      CubeTemplate::Group g = add_group(CubeTemplate::kNever, e, 0, simplices);
      g.finer = 1;
      t->groups.push_back(g);
    }
  }
  return t;
}

}  // namespace

const CubeTemplate& CubeTemplateFor(int d) {
  static std::once_flag once[kMaxDim + 1];
  static std::unique_ptr<CubeTemplate> table[kMaxDim + 1];
  std::call_once(once[d], [d] { table[d] = BuildTemplate(d); });
  return *table[d];
}

}  // namespace diamesh
