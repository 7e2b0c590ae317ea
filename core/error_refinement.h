// The adaptive meshes of the paper's Section 6 from one scalar field and
// one threshold epsilon: a cube mesh C refined top-down while a cube's
// interpolation error exceeds epsilon, and a hierarchy of diamonds refined,
// with closure, while a diamond's error exceeds it (Sigma_d).
#ifndef DIAMESH_CORE_ERROR_REFINEMENT_H_
#define DIAMESH_CORE_ERROR_REFINEMENT_H_

#include "absl/status/statusor.h"
#include "core/cube_mesh.h"
#include "core/diamond_hierarchy.h"
#include "core/scalar_field.h"

namespace diamesh {

// C before balancing: from the root, a cube is split while its level is
// below N and CubeError(field, N, cube) > epsilon (absolute units).
// [in] field on the (2^N + 1)^d vertex grid (CheckVertexGrid). Morton order.
absl::StatusOr<CubeMesh> RefineCubesByError(const ScalarField& field, int N, double epsilon);

// Sigma_d's hierarchy: from the unrefined root, every leaf diamond (a
// diamond with simplices in the mesh) whose DiamondError exceeds epsilon
// and that has children is refined with its closure, until none is left.
// [in] field on the (2^N + 1)^d grid, which is the hierarchy's grid.
absl::StatusOr<DiamondHierarchy> RefineDiamondsByError(const ScalarField& field, int N,
                                                       double epsilon);

}  // namespace diamesh

#endif  // DIAMESH_CORE_ERROR_REFINEMENT_H_
