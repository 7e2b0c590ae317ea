// Test inputs: nested hypercubic meshes the project generates itself.
#ifndef DIAMESH_CORE_CUBES_CUBE_MESH_GENERATORS_H_
#define DIAMESH_CORE_CUBES_CUBE_MESH_GENERATORS_H_

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string_view>

#include "absl/status/statusor.h"
#include "core/grid/cube_mesh.h"

namespace diamesh {

enum class GeneratorKind {
  kUniform,  // every cube at the level
  kSphere,   // refine the cubes that meet the sphere |x - 0.5| = 0.375
  kPoint,    // refine the cubes that contain one point: the worst case for
             // balancing (a cascade of levels around the point)
  kRandom,   // refine each cube with probability min(1, 3 / 2^d), seeded
};

std::optional<GeneratorKind> ParseGeneratorKind(std::string_view name);

// kSphere's radius, about the domain's centre.
inline constexpr double kGeneratorSphereRadius = 0.375;

// GenerateCubeMesh's test: a cube below the level is split iff it returns
// true. [in] d supported.
std::function<bool(const Cube&)> GeneratorRefineTest(int d, GeneratorKind kind,
                                                     uint64_t seed = 1);

// kPoint's point for a seed, in (0.3, 0.7)^d (entries >= d are zero).
std::array<double, kMaxDim> GeneratorPoint(int d, uint64_t seed);

// [in] d, level: supported (MaxLevel). [in] seed: used by kRandom and to
// place kPoint's point. The result is in Morton order; it is not balanced.
absl::StatusOr<CubeMesh> GenerateCubeMesh(int d, GeneratorKind kind, int level,
                                          uint64_t seed = 1);

// Whether the closed cube meets the sphere of the radius about the
// domain's centre (1/2, ..., 1/2).
bool CubeMeetsSphere(int d, const Cube& c, double radius);

// A mixing hash (splitmix64), stable across platforms.
uint64_t Mix64(uint64_t x);

}  // namespace diamesh

#endif  // DIAMESH_CORE_CUBES_CUBE_MESH_GENERATORS_H_
