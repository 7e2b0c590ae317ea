#include "core/cubes/cube_mesh_generators.h"

#include <algorithm>
#include <cmath>

namespace diamesh {

std::optional<GeneratorKind> ParseGeneratorKind(std::string_view name) {
  if (name == "uniform") return GeneratorKind::kUniform;
  if (name == "sphere") return GeneratorKind::kSphere;
  if (name == "point") return GeneratorKind::kPoint;
  if (name == "random") return GeneratorKind::kRandom;
  return std::nullopt;
}

uint64_t Mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

bool CubeMeetsSphere(int d, const Cube& c, double radius) {
  // The cube meets the sphere iff the nearest point of the cube is inside
  // it and the farthest is outside.
  const double side = std::ldexp(1.0, -c.level);
  double near = 0, far = 0;
  for (int k = 0; k < d; ++k) {
    const double lo = c.pos[k] * side - 0.5, hi = lo + side;
    const double n = lo > 0 ? lo : (hi < 0 ? -hi : 0.0);
    const double f = std::max(std::abs(lo), std::abs(hi));
    near += n * n;
    far += f * f;
  }
  const double r2 = radius * radius;
  return near <= r2 && far >= r2;
}

std::array<double, kMaxDim> GeneratorPoint(int d, uint64_t seed) {
  // Off every dyadic grid line (almost surely), so the cascade is generic.
  std::array<double, kMaxDim> p{};
  for (int k = 0; k < d; ++k) {
    p[k] = 0.3 + 0.4 * static_cast<double>(Mix64(seed * 31 + k) >> 11) * 0x1p-53;
  }
  return p;
}

std::function<bool(const Cube&)> GeneratorRefineTest(int d, GeneratorKind kind, uint64_t seed) {
  switch (kind) {
    case GeneratorKind::kUniform:
      return [](const Cube&) { return true; };
    case GeneratorKind::kSphere:
      return [d](const Cube& c) { return CubeMeetsSphere(d, c, kGeneratorSphereRadius); };
    case GeneratorKind::kPoint: {
      const std::array<double, kMaxDim> p = GeneratorPoint(d, seed);
      return [d, p](const Cube& c) {
        const double side = std::ldexp(1.0, -c.level);
        for (int k = 0; k < d; ++k) {
          if (p[k] < c.pos[k] * side || p[k] > (c.pos[k] + 1) * side) return false;
        }
        return true;
      };
    }
    case GeneratorKind::kRandom: {
      const double prob = std::min(1.0, 3.0 / static_cast<double>(1u << d));
      return [d, seed, prob](const Cube& c) {
        if (c.level == 0) return true;
        const uint64_t h = Mix64(Mix64(seed) ^ Mix64(MortonEncode(d, c.level, c.pos) * 64 + c.level));
        return static_cast<double>(h >> 11) * 0x1p-53 < prob;
      };
    }
  }
  return [](const Cube&) { return false; };
}

absl::StatusOr<CubeMesh> GenerateCubeMesh(int d, GeneratorKind kind, int level,
                                          uint64_t seed) {
  if (kind != GeneratorKind::kUniform && kind != GeneratorKind::kSphere &&
      kind != GeneratorKind::kPoint && kind != GeneratorKind::kRandom) {
    return absl::InvalidArgumentError("unknown generator kind");
  }
  return RefineWhile(d, level, GeneratorRefineTest(d, kind, seed));
}

}  // namespace diamesh
