#include "core/cubes/size_estimate.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>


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

uint64_t SimplexCountBound(int d, uint64_t cubes) {
  return SaturatingMul(cubes, static_cast<uint64_t>(Factorial(d)) << d);
}

}  // namespace diamesh
