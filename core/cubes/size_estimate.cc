#include "core/cubes/size_estimate.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

#include "absl/container/flat_hash_set.h"

namespace diamesh {
namespace {

constexpr uint64_t kMax = std::numeric_limits<uint64_t>::max();

// 1 + (2^d - 1) * split: the leaves of a 2^d-tree with that many split nodes.
uint64_t LeavesOf(int d, uint64_t split) {
  return SaturatingAdd(1, SaturatingMul((uint64_t{1} << d) - 1, split));
}

// Cells of the level-j grid: 2^(d j), d j <= 60 for supported levels.
uint64_t GridCells(int d, int j) { return uint64_t{1} << (d * j); }

// The volume of the d-ball of radius r.
double BallVolume(int d, double r) {
  return std::pow(M_PI, d / 2.0) / std::tgamma(d / 2.0 + 1) * std::pow(r, d);
}

}  // namespace

uint64_t SaturatingMul(uint64_t a, uint64_t b) {
  unsigned __int128 p = static_cast<unsigned __int128>(a) * b;
  return p > kMax ? kMax : static_cast<uint64_t>(p);
}

uint64_t SaturatingAdd(uint64_t a, uint64_t b) { return a > kMax - b ? kMax : a + b; }

CountEstimate EstimateGeneratedCubes(int d, GeneratorKind kind, int level, uint64_t seed) {
  using E = CountEstimate;
  if (level == 0) return {1, E::kExact};
  switch (kind) {
    case GeneratorKind::kUniform:
    case GeneratorKind::kRandom:
      return {GridCells(d, level), kind == GeneratorKind::kUniform ? E::kExact : E::kAtMost};
    case GeneratorKind::kPoint: {
      // A level-j cube holds the point in its closure in each axis where
      // the point is not on the level-j grid (one cube), or on it (two).
      const std::array<double, kMaxDim> p = GeneratorPoint(d, seed);
      uint64_t split = 0;
      for (int j = 0; j < level; ++j) {
        uint64_t cells = 1;
        for (int k = 0; k < d; ++k) {
          const double t = std::ldexp(p[k], j);
          if (t == std::floor(t)) cells *= 2;
        }
        split += cells;
      }
      return {LeavesOf(d, split), E::kExact};
    }
    case GeneratorKind::kSphere: {
      // A level-j cube meeting the sphere lies within its diameter
      // sqrt(d) h of it, so the cubes of that level number at most the
      // shell's volume over h^d. The slack covers rounding here and in
      // CubeMeetsSphere.
      const double r = kGeneratorSphereRadius;
      uint64_t split = 0;
      for (int j = 0; j < level; ++j) {
        const double h = std::ldexp(1.0, -j);
        const double w = std::sqrt(static_cast<double>(d)) * h * (1 + 1e-9) + 1e-12;
        const double shell = BallVolume(d, r + w) - (r > w ? BallVolume(d, r - w) : 0.0);
        const double cells = std::ceil(shell / std::pow(h, d) * (1 + 1e-9)) + 1;
        const uint64_t grid = GridCells(d, j);
        split = SaturatingAdd(split, cells >= static_cast<double>(grid)
                                         ? grid
                                         : static_cast<uint64_t>(cells));
      }
      return {LeavesOf(d, split), E::kAtMost};
    }
  }
  return {GridCells(d, level), E::kAtMost};
}

uint64_t GeneratedCubesLowerBound(int d, GeneratorKind kind, int level, uint64_t seed) {
  switch (kind) {
    case GeneratorKind::kUniform:
    case GeneratorKind::kPoint:
      return EstimateGeneratedCubes(d, kind, level, seed).count;
    case GeneratorKind::kSphere: {
      const double r = kGeneratorSphereRadius;
      // |S| = d vol(B_r) / r for the sphere of radius r in d dimensions.
      const double surface = d * BallVolume(d, r) / r;
      const double cubes = 0.5 * surface * std::ldexp(1.0, level * (d - 1)) / (2.0 * d);
      if (cubes >= 1.8e19) return kMax;
      return std::max<uint64_t>(1, static_cast<uint64_t>(cubes));
    }
    case GeneratorKind::kRandom:
      return 1;
  }
  return 1;
}

uint64_t CountGeneratedCubes(int d, GeneratorKind kind, int level, uint64_t seed,
                             uint64_t stop_above) {
  const std::function<bool(const Cube&)> split = GeneratorRefineTest(d, kind, seed);
  const uint64_t more = (uint64_t{1} << d) - 1;  // cubes added per split
  uint64_t count = 1;
  std::vector<Cube> stack = {Cube{}};
  while (!stack.empty() && count <= stop_above) {
    const Cube c = stack.back();
    stack.pop_back();
    if (c.level >= level || !split(c)) continue;
    count = SaturatingAdd(count, more);
    for (unsigned j = 0; j <= more; ++j) stack.push_back(ChildCube(d, c, j));
  }
  return count;
}

namespace {

// The split nodes of the mesh's tree per level (Morton codes, sorted),
// levels 0 .. MaxLevelOf(mesh) - 1.
std::vector<std::vector<uint64_t>> SplitNodes(const CubeMesh& mesh) {
  const int d = mesh.dim;
  const int top = MaxLevelOf(mesh);
  std::vector<std::vector<uint64_t>> by_level(top + 1), split(top);
  for (const Cube& c : mesh.cubes) by_level[c.level].push_back(MortonEncode(d, c.level, c.pos));
  for (int j = top - 1; j >= 0; --j) {
    std::vector<uint64_t>& s = split[j];
    for (uint64_t code : by_level[j + 1]) s.push_back(code >> d);
    if (j + 1 < top) {
      for (uint64_t code : split[j + 1]) s.push_back(code >> d);
    }
    std::sort(s.begin(), s.end());
    s.erase(std::unique(s.begin(), s.end()), s.end());
  }
  return split;
}

}  // namespace

uint64_t BalancedCubesBound(const CubeMesh& mesh) {
  const int d = mesh.dim;
  if (mesh.cubes.size() <= 1) return mesh.cubes.size();
  const int top = MaxLevelOf(mesh);
  std::vector<uint64_t> at(top + 1, 0);
  for (const Cube& c : mesh.cubes) ++at[c.level];
  uint64_t neighbourhood = 1;
  for (int k = 0; k < d; ++k) neighbourhood *= 3;
  // The input's split nodes of level j cover what the finer cubes cover.
  uint64_t split_below = 0, bound = 0;
  for (int j = top - 1; j >= 0; --j) {
    split_below = (at[j + 1] + split_below) >> d;
    bound = SaturatingAdd(bound, std::min(GridCells(d, j),
                                          SaturatingMul(neighbourhood, split_below)));
  }
  return LeavesOf(d, bound);
}

uint64_t BalancedCubesCloserBound(const CubeMesh& mesh) {
  const int d = mesh.dim;
  if (mesh.cubes.size() <= 1) return mesh.cubes.size();
  const std::vector<std::vector<uint64_t>> split = SplitNodes(mesh);
  uint64_t offsets = 1;
  for (int k = 0; k < d; ++k) offsets *= 3;
  uint64_t bound = 0;
  absl::flat_hash_set<uint64_t> near;
  for (int j = 0; j < static_cast<int>(split.size()); ++j) {
    near.clear();
    const int64_t side = int64_t{1} << j;
    for (uint64_t code : split[j]) {
      const Point p = MortonDecode(d, j, code);
      for (uint64_t o = 0; o < offsets; ++o) {
        Point q = p;
        bool inside = true;
        uint64_t rest = o;
        for (int k = 0; k < d && inside; ++k) {
          const int64_t x = int64_t{p[k]} + static_cast<int64_t>(rest % 3) - 1;
          rest /= 3;
          inside = x >= 0 && x < side;
          q[k] = static_cast<uint32_t>(x);
        }
        if (inside) near.insert(MortonEncode(d, j, q));
      }
    }
    bound += near.size();
  }
  return LeavesOf(d, bound);
}

uint64_t SimplexCountBound(int d, uint64_t cubes) {
  return SaturatingMul(cubes, static_cast<uint64_t>(Factorial(d)) << d);
}

}  // namespace diamesh
