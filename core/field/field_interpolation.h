// Values of a vertex-grid field away from its samples: multilinear
// interpolation in the level-N grid cell that holds a point. Meshes whose
// vertices lie on a finer grid (cube and diamond centres are on grid N+1)
// get their vertex values this way, for isosurfaces and for .vtu point data.
#ifndef DIAMESH_CORE_FIELD_FIELD_INTERPOLATION_H_
#define DIAMESH_CORE_FIELD_FIELD_INTERPOLATION_H_

#include <vector>

#include "core/field/scalar_field.h"
#include "core/grid/simplex_mesh.h"

namespace diamesh {

// [in] field on the (2^N + 1)^d vertex grid (CheckVertexGrid); [in] x: d
// coordinates, clamped to [0,1]. Exact at the samples; at the half-way
// points of grid N+1, the average of the 2^k samples around them.
double InterpolateField(const ScalarField& field, int N, const double* x);

// InterpolateField at every vertex of mesh (mesh.dim == field.dim).
std::vector<float> FieldAtVertices(const ScalarField& field, int N, const SimplexMesh& mesh);

}  // namespace diamesh

#endif  // DIAMESH_CORE_FIELD_FIELD_INTERPOLATION_H_
