// Checks on triangulations, as library functions for tests and the CLI.
#ifndef DIAMESH_CORE_VALIDATE_VALIDATE_H_
#define DIAMESH_CORE_VALIDATE_VALIDATE_H_

#include <cstdint>

#include "absl/status/status.h"
#include "core/grid/cube_mesh.h"
#include "core/grid/simplex_mesh.h"

namespace diamesh {

// Every vertex index in range and every simplex non-degenerate; every
// (d-1)-facet is shared by exactly two simplices, or by one when it lies in
// a face of the domain's boundary. FAILED_PRECONDITION names the facet.
absl::Status CheckConforming(const SimplexMesh& mesh);

// The simplices' signed volumes sum to exactly the volume of [0,1]^d, in
// exact integer arithmetic (determinants on the integer grid), as a
// viewer's integration sees them: an inverted simplex subtracts.
absl::Status CheckVolume(const SimplexMesh& mesh);

// Every simplex is positively oriented: det(v_1 - v_0, ..., v_d - v_0) > 0,
// exact. FAILED_PRECONDITION counts the others and names the first.
absl::Status CheckOrientation(const SimplexMesh& mesh);

// det(v_1 - v_0, ..., v_d - v_0) on the integer grid (d! times the signed
// volume), exact.
__int128 SignedScaledVolume(const SimplexMesh& mesh, size_t simplex);

// d! times the volume of the simplex on the integer grid (|det|), exact.
unsigned __int128 ScaledVolume(const SimplexMesh& mesh, size_t simplex);

// The number of similarity classes among the simplices. Two simplices are
// put in one class when their squared edge lengths, divided by their gcd,
// give the same sorted rows of the distance matrix (an invariant of
// similarity, so this never overcounts).
int CountShapeClasses(const SimplexMesh& mesh);

// The largest number of simplices incident to one vertex.
int64_t MaxValence(const SimplexMesh& mesh);

// The number of distinct diamonds that own at least one simplex (the paper's
// count), from the spine midpoints. Needs mesh.diamond_class.
int64_t CountDiamonds(const SimplexMesh& mesh);

// Theorem 5.1: |C| d! <= |sigma| <= |C| 2^d d!.
absl::Status CheckTheorem51(const SimplexMesh& mesh, size_t num_cubes);

// The closed form of the simplex count of Algorithm 2, computed from the
// cubes alone: the sum over cubes h of d! plus (d-k)! k! for every face of h
// of dimension k >= 1 that contains a refined edge of h.
// [in] mesh: edge-balanced. [in] refine_every_cube_centre: the variant.
int64_t ClosedFormSimplexCount(const CubeMesh& mesh,
                               bool refine_every_cube_centre = false);

// All of the above that apply (conformity, orientation, volume, shapes,
// Theorem 5.1), plus the valence bound 2^d d!.
absl::Status CheckTriangulation(const SimplexMesh& mesh, size_t num_cubes);

}  // namespace diamesh

#endif  // DIAMESH_CORE_VALIDATE_VALIDATE_H_
