// Nested hypercubic meshes: the leaves of a 2^d-tree over [0,1]^d.
#ifndef DIAMESH_CORE_GRID_CUBE_MESH_H_
#define DIAMESH_CORE_GRID_CUBE_MESH_H_

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/grid/hypercube.h"

namespace diamesh {

// The leaves of a nested hypercubic mesh, in no particular order unless a
// function says so. Valid meshes tile [0,1]^d without overlap.
struct CubeMesh {
  int dim = 0;
  std::vector<Cube> cubes;
};

// The largest level among the cubes (0 for an empty mesh).
int MaxLevelOf(const CubeMesh& mesh);

// Why a cube list does not tile the domain.
struct TilingError {
  enum Kind { kOverlap, kGap } kind;
  size_t cube;   // index into mesh.cubes of the offending cube
  size_t other;  // kOverlap: the cube it overlaps
  std::string message;
};

// Checks levels and positions against the dimension's limits.
// Returns the index of the first bad cube and why, or nullopt.
std::optional<std::pair<size_t, std::string>> FindRangeError(
    const CubeMesh& mesh);

// [in] mesh with cubes in range. Returns nullopt when the cubes tile the
// domain exactly: no overlap, no gap. O(n): linear when the cubes are in
// Morton order, a radix sort otherwise.
std::optional<TilingError> FindTilingError(const CubeMesh& mesh);

// OK when the dimension is supported, every cube is in range, and the cubes
// tile the domain; INVALID_ARGUMENT naming the cube otherwise.
absl::Status ValidateCubeMesh(const CubeMesh& mesh);

// The indices of the cubes in Morton (depth-first) order, ties in input
// order; empty when the cubes are in that order already. O(n): a radix sort.
// [in] mesh with cubes in range.
std::vector<size_t> MortonPermutation(const CubeMesh& mesh);

// Sorts the cubes into Morton order (stable, O(n)).
void SortMorton(CubeMesh& mesh);

// Builds the mesh by regular refinement from the root: a cube is split while
// its level is below max_level and refine(cube) is true. Morton order.
// [in] d in [kMinDim, kMaxDim], max_level in [0, MaxLevel(d)].
absl::StatusOr<CubeMesh> RefineWhile(
    int d, int max_level, const std::function<bool(const Cube&)>& refine);

// The 2^d children of a cube, child j at the upper side of axis k iff bit k.
Cube ChildCube(int d, const Cube& c, unsigned j);

std::string CubeToString(int d, const Cube& c);

}  // namespace diamesh

#endif  // DIAMESH_CORE_GRID_CUBE_MESH_H_
