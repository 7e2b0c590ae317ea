// Isosurfaces by marching simplices: the field is linear inside each
// simplex (barycentric interpolation of the vertex values), so the level
// set {f = iso} is one polygon per simplex, and the pieces of neighbouring
// simplices meet exactly when the mesh is conforming (Sigma_h, Sigma_p,
// Sigma_d). 3D tetrahedra give triangles; 2D triangles give segments.
//
// Conventions.
//   - A vertex is "above" when value >= iso and "below" otherwise: a value
//     equal to iso counts as above (symbolic perturbation, iso - epsilon).
//     So every crossed mesh edge has one endpoint strictly below, and the
//     surface has the topology of the level set at iso - epsilon: never a
//     triangle with a repeated vertex, never two copies of one triangle,
//     never an edge shared by more than two triangles. Where vertex values
//     equal iso exactly the crossing points sit on those mesh vertices, so
//     distinct surface vertices can coincide in space (zero-length edges);
//     the mesh stays combinatorially watertight.
//   - Each crossing point is keyed by its mesh edge (the sorted pair of
//     vertex indices), so pieces of neighbouring simplices share vertices.
//     Its position is below + t (above - below), t = (iso - f_b)/(f_a - f_b).
//   - Orientation follows the gradient: the normal of a triangle (right-hand
//     rule) and the right-hand normal (dy, -dx) of a segment point from
//     below towards above (outward for a signed distance).
//   - Points are in the unit cube [0, 1]^d: mesh coordinates / 2^grid. They
//     always have 3 coordinates; in 2D the third is 0.
#ifndef DIAMESH_CORE_SURFACE_ISOSURFACE_H_
#define DIAMESH_CORE_SURFACE_ISOSURFACE_H_

#include <cstdint>
#include <functional>
#include <ostream>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/grid/cube_mesh.h"
#include "core/grid/simplex_mesh.h"

namespace diamesh {

struct TriangleMesh {
  // 3: triangles (3 indices per cell); 2: segments (2 indices per cell).
  int dim = 3;
  std::vector<double> points;       // 3 per vertex
  std::vector<uint32_t> triangles;  // dim per cell

  size_t num_points() const { return points.size() / 3; }
  size_t num_cells() const { return dim ? triangles.size() / dim : 0; }
};

// [in] mesh: a simplicial mesh of dimension 2 or 3 (INVALID_ARGUMENT for
// other dimensions); [in] vertex_values: one finite value per mesh vertex;
// [in] iso: finite. INVALID_ARGUMENT otherwise. Quads (two vertices below,
// two above) are split along their shorter diagonal. Deterministic.
absl::StatusOr<TriangleMesh> ExtractIsosurface(
    const SimplexMesh& mesh, const std::vector<float>& vertex_values,
    double iso);

// The contrast: marching simplices straight on the non-conforming octree C,
// cell by cell. Each cube is split into its own d! Kuhn simplices using only
// its own 2^d corner values f(corner); crossing points are keyed by the
// geometric position of the edge, so cells that share a whole edge share the
// point, but where a coarse cube meets finer ones (a T-junction: the fine
// side has a vertex at the midpoint of the coarse edge or face) the two
// sides interpolate differently and the surface has cracks there.
// [in] cubes: a valid mesh of dimension 2 or 3; INVALID_ARGUMENT otherwise.
absl::StatusOr<TriangleMesh> ExtractIsosurfaceFromCubes(
    const CubeMesh& cubes, const std::function<double(const double*)>& f,
    double iso);

enum class PlyFormat { kAscii, kBinaryLittleEndian };

// PLY: float x, y, z per vertex; "face" (list uchar int vertex_indices) for
// triangles, "edge" (int vertex1, int vertex2) for segments. Returns an
// error when the stream fails.
absl::Status WritePly(const TriangleMesh& mesh, std::ostream& out,
                      PlyFormat format = PlyFormat::kBinaryLittleEndian);
// Wavefront OBJ: "v x y z", then "f a b c" (1-based) or "l a b" for segments.
absl::Status WriteObj(const TriangleMesh& mesh, std::ostream& out);

// The facets of the surface's cells: edges of triangles, endpoints of
// segments. A facet lies on the domain boundary when, for some axis
// k < dim, all its points have coordinate k equal to domain_lo, or all
// equal to domain_hi.
struct WatertightCensus {
  int64_t facets = 0;            // distinct facets
  int64_t open_interior = 0;     // interior facets in one cell (cracks)
  int64_t boundary_single = 0;   // boundary facets in one cell (expected)
  int64_t non_manifold = 0;      // facets in three or more cells
  int64_t misoriented = 0;       // two cells traversing the facet alike
  int64_t degenerate_cells = 0;  // cells with a repeated or bad index
};
WatertightCensus CountWatertight(const TriangleMesh& mesh, double domain_lo,
                                 double domain_hi);

// OK when the surface is closed: every facet (edge of a triangle) is shared
// by exactly two cells, except facets on the domain boundary, which belong
// to one (or to two where the surface touches the boundary along vertices
// whose value is exactly iso), and no cell repeats an index. Orientation is
// not checked here (see WatertightCensus::misoriented).
// FAILED_PRECONDITION naming the first bad facet (in cell order) otherwise.
absl::Status CheckWatertight(const TriangleMesh& mesh, double domain_lo = 0.0,
                             double domain_hi = 1.0);

}  // namespace diamesh

#endif  // DIAMESH_CORE_SURFACE_ISOSURFACE_H_
