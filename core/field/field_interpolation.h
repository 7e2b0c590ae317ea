// Values of a vertex-grid field away from its samples: multilinear
// interpolation in the level-N grid cell that holds a point. Meshes whose
// vertices lie on a finer grid (cube and diamond centres are on grid N+1)
// get their vertex values this way, for isosurfaces and for .vtu point data.
#ifndef DIAMESH_CORE_FIELD_FIELD_INTERPOLATION_H_
#define DIAMESH_CORE_FIELD_FIELD_INTERPOLATION_H_

#include <functional>
#include <vector>

#include "core/field/scalar_field.h"
#include "core/grid/simplex_mesh.h"

namespace diamesh {

// [in] field on the (2^N + 1)^d vertex grid (CheckVertexGrid); [in] x: d
// coordinates, clamped to [0,1]. Exact at the samples; at the half-way
// points of grid N+1, the average of the 2^k samples around them.
double InterpolateField(const ScalarField& field, int N, const double* x);

// InterpolateField at the point p / 2^grid of a vertex grid grid >= N, in
// integers: [in] 0 <= p_k <= 2^grid. Exact at the samples (then no
// arithmetic at all), which is every point when grid == N.
double FieldAtGridPoint(const ScalarField& field, int N, int grid, const Point& p);

// The field at every vertex of mesh (mesh.dim == field.dim): FieldAtGridPoint
// when mesh.grid >= N, InterpolateField otherwise.
std::vector<float> FieldAtVertices(const ScalarField& field, int N, const SimplexMesh& mesh);

// Any function f of x in [0,1]^d at every vertex of mesh, x = coords / 2^grid.
std::vector<float> SampleAtVertices(const SimplexMesh& mesh,
                                    const std::function<double(const double*)>& f);

}  // namespace diamesh

#endif  // DIAMESH_CORE_FIELD_FIELD_INTERPOLATION_H_
