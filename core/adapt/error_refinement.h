// The adaptive meshes of the paper's Section 6 from one scalar field and
// one threshold epsilon: a cube mesh C refined top-down while a cube's
// interpolation error exceeds epsilon, and a hierarchy of diamonds refined,
// with closure, while a diamond's error exceeds it (Sigma_d).
#ifndef DIAMESH_CORE_ADAPT_ERROR_REFINEMENT_H_
#define DIAMESH_CORE_ADAPT_ERROR_REFINEMENT_H_

#include <functional>

#include "absl/status/statusor.h"
#include "core/field/scalar_field.h"
#include "core/grid/cube_mesh.h"
#include "core/hierarchy/diamond_hierarchy.h"

namespace diamesh {

// C before balancing: from the root, a cube is split while its level is
// below N and CubeError(field, N, cube) > epsilon (absolute units).
// [in] field on the (2^N + 1)^d vertex grid (CheckVertexGrid). Morton order.
absl::StatusOr<CubeMesh> RefineCubesByError(const ScalarField& field, int N, double epsilon);

// Sigma_d's hierarchy: from the unrefined root, every leaf diamond (a
// diamond with simplices in the mesh) whose DiamondError exceeds epsilon
// and whose centre is a sample is refined with its closure, until none is
// left. [in] field on the (2^N + 1)^d grid.
//
// The hierarchy is over grid N + 1, whose even points are the samples
// (coordinates twice the field's). Over grid N it could not refine the
// class-(d-1), scale-0 diamonds of the sample grid, whose children (the
// level-N cells, class 0) are centred at half-grid points; over N + 1
// those are class d-1, scale 1, and their children are class 0, scale 0.
// Those level-N cells are never refined (their centre is no sample and
// their DiamondError is 0, interpolation_error.h), so every vertex of the
// mesh is a sample, and at epsilon = 0 on a field with no linear patches
// the mesh is the Kuhn triangulation of all level-N cells: the uniform
// cube mesh of level N triangulated. The finest level N is thus reached,
// and hierarchy.grid() == N + 1: consumers map its coordinates to the unit
// cube with 2^(N+1) (SimplexMesh::grid of the decoded mesh does).
// INVALID_ARGUMENT if the field is not such a grid, or N + 1 exceeds
// MaxGridLevel(d) (CheckVertexGrid already bounds N by MaxLevel(d)).
absl::StatusOr<DiamondHierarchy> RefineDiamondsByError(const ScalarField& field, int N,
                                                       double epsilon);

// A coarser level of detail of a hierarchy: the upward closure of full's
// refined diamonds whose DiamondError(field, N, ., epsilon) exceeds epsilon.
// [in] field on the (2^N + 1)^d grid with N == full.grid(). interrupt, when
// given, is called every 256 diamonds; its first error ends the work and is
// returned.
absl::StatusOr<DiamondHierarchy> LevelOfDetail(
    const DiamondHierarchy& full, const ScalarField& field, int N, double epsilon,
    const std::function<absl::Status()>& interrupt = nullptr);

}  // namespace diamesh

#endif  // DIAMESH_CORE_ADAPT_ERROR_REFINEMENT_H_
