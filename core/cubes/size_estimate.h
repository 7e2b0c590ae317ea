// How big a mesh will be, from the inputs of the step that would build it,
// so that a caller can refuse what cannot fit before spending the memory.
//
// Every count saturates at UINT64_MAX instead of overflowing. Each says
// whether it is exact, an upper bound or (a count stopped past a limit) a
// lower bound.
#ifndef DIAMESH_CORE_CUBES_SIZE_ESTIMATE_H_
#define DIAMESH_CORE_CUBES_SIZE_ESTIMATE_H_

#include <cstdint>

#include "core/cubes/cube_mesh_generators.h"
#include "core/grid/cube_mesh.h"

namespace diamesh {

struct CountEstimate {
  enum Kind { kExact, kAtMost, kAtLeast };
  uint64_t count = 0;  // saturated at UINT64_MAX
  Kind kind = kExact;
};

// The number of cubes GenerateCubeMesh(d, kind, level, seed) makes, without
// making them, in O(level) time:
//   kUniform: 2^(d level), exact;
//   kPoint:   exact (per level, the cubes whose closure holds the point);
//   kSphere:  an upper bound (per level, the cubes meeting the sphere lie in
//             a shell of half-width sqrt(d) 2^-level about it);
//   kRandom:  the uniform count, an upper bound.
// [in] d supported, level in [0, MaxLevel(d)].
CountEstimate EstimateGeneratedCubes(int d, GeneratorKind kind, int level, uint64_t seed = 1);

// A lower bound on the cubes GenerateCubeMesh(d, kind, level, seed) makes,
// in O(1): exact for kUniform and kPoint; for kSphere, the level-L cubes
// meeting the sphere are leaves, and each holds at most 2d h^(d-1) of its
// surface (a convex body inside a cube has no more boundary than the cube:
// apply it to ball and cube), so there are at least |S| / (2d h^(d-1)) of
// them, halved for the generator's rounding; kRandom: 1.
uint64_t GeneratedCubesLowerBound(int d, GeneratorKind kind, int level, uint64_t seed = 1);

// The exact number of cubes GenerateCubeMesh(d, kind, level, seed) makes,
// found by running its refinement test on the split cubes only (nothing is
// stored: O(level 2^d) memory), but once the count exceeds stop_above it
// stops and returns some count > stop_above. Time: O(min(count, stop_above)
// / (2^d - 1)) tests. [in] as EstimateGeneratedCubes.
uint64_t CountGeneratedCubes(int d, GeneratorKind kind, int level, uint64_t seed,
                             uint64_t stop_above);

// The cubes of Balance(mesh, c) are counted by the balancer itself, before
// it builds them (Balancer::Run with a limit, core/cubes/balance.h).

// Theorem 5.1's upper bound on the simplices of the triangulation of an
// edge-balanced mesh of `cubes` cubes (either variant): cubes 2^d d!.
// ClosedFormSimplexCount (validate.h) gives the exact count from the cubes.
uint64_t SimplexCountBound(int d, uint64_t cubes);

// a * b and a + b, saturated at UINT64_MAX.
uint64_t SaturatingMul(uint64_t a, uint64_t b);
uint64_t SaturatingAdd(uint64_t a, uint64_t b);

}  // namespace diamesh

#endif  // DIAMESH_CORE_CUBES_SIZE_ESTIMATE_H_
