// The Delaunay-based triangulation Sigma_p of an edge-balanced octree
// (Plantinga & Vegter, "Isotopic meshing of implicit surfaces", 2007), the
// baseline of Section 6 and Table 1 of Weiss & De Floriani. 3D only.
//
//   - Every cube gets a Steiner vertex at its centre; no vertex is added to
//     a face.
//   - Each square face of a cube is triangulated from the vertices of the
//     octree C on its boundary: its 4 corners and those edge midpoints that
//     are vertices of C. When the face centre is a vertex of C (the
//     neighbour across the face is refined), the face is first split into
//     its 4 sub-squares, the faces of the neighbour's cubes, and each
//     sub-square is triangulated the same way from its own boundary
//     vertices. In an edge-balanced octree no other vertex of C lies on a
//     face.
//   - Each cube is the union of the cones from its centre over its face
//     triangles: one tetrahedron (centre, triangle) per face triangle, so a
//     cube has 12 + 2 (refined edges) + 2 (split faces) tetrahedra.
//
// The face rule (SquareDelaunay) depends only on the square and the set of
// its vertices, in the absolute frame of the face, so both cubes that share
// a face (or a sub-square) triangulate it identically. It is the Delaunay
// triangulation of the boundary points (all in convex position), with this
// tie-break for co-circular points: the points are listed counter-clockwise
// in the face's (u, v) frame (u < v the two in-plane axes, in axis order),
// starting at the corner of minimum (u, v); the polygon is triangulated
// recursively from its first edge (p_0, p_1), whose apex is the FIRST point
// p_j in that order whose circumcircle with p_0, p_1 has no point strictly
// inside; then the two sub-polygons (p_1 .. p_j) and (p_j .. p_0) are
// triangulated by the same rule. A plain square thus gets the diagonal from
// its (min u, min v) corner to its (max u, max v) corner.
#ifndef DIAMESH_CORE_BASELINE_PLANTINGA_VEGTER_H_
#define DIAMESH_CORE_BASELINE_PLANTINGA_VEGTER_H_

#include <array>
#include <vector>

#include "absl/status/statusor.h"
#include "core/grid/cube_mesh.h"
#include "core/grid/simplex_mesh.h"

namespace diamesh {

// The 8 boundary positions of a square face, counter-clockwise in its
// (u, v) frame, in units of half the side: even positions are corners,
// odd ones edge midpoints.
//   0 (0,0)  1 (1,0)  2 (2,0)  3 (2,1)  4 (2,2)  5 (1,2)  6 (0,2)  7 (0,1)
inline constexpr std::array<std::array<int, 2>, 8> kSquareBoundary{{
    {0, 0}, {1, 0}, {2, 0}, {2, 1}, {2, 2}, {1, 2}, {0, 2}, {0, 1}}};

// The face rule above for the square whose present edge midpoints are
// selected by midpoint_mask (bit m: position 2m + 1, i.e. bit 0 the edge
// v = 0, bit 1 u = 2, bit 2 v = 2, bit 3 u = 0). Returns (n - 2) triangles
// of boundary positions, each counter-clockwise in (u, v), n being the
// number of points. [in] midpoint_mask < 16.
const std::vector<std::array<int, 3>>& SquareDelaunay(unsigned midpoint_mask);

// [in] mesh: a valid edge-balanced octree (d = 3); INVALID_ARGUMENT
// otherwise (wrong dimension, invalid tiling, not edge-balanced).
// The vertex grid is MaxLevelOf(mesh) + 1 (cube centres are half-integers
// at the finest level). Vertices: the cube corners first, sorted by (z, y,
// x) (PackPoint order), then the cube centres in cube order.
// RESOURCE_EXHAUSTED at 2^31 - 1 vertices or 2^31 point lookups (about
// 8e7 cubes). The corners are found by sorting the cubes' points and
// merging them with the sorted corners, not by hash probes (Algorithm 1's
// cache), whose misses dominated on octrees larger than the caches.
// Tetrahedra are grouped by cube in cube order, positively oriented, with
// SimplexMesh::level set to the cube level; diamond_class is empty.
absl::StatusOr<SimplexMesh> TriangulatePlantingaVegter(const CubeMesh& mesh);

}  // namespace diamesh

#endif  // DIAMESH_CORE_BASELINE_PLANTINGA_VEGTER_H_
