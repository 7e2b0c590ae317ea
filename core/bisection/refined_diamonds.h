// The diamonds that Algorithm 2 refines inside the cubes of an edge-balanced
// nested hypercubic mesh C, each counted once however many cubes refine it:
// Table 1's "refined" column for Sigma_h.
//
// A k-face of a cube (1 <= k <= d, the cube itself included) is refined iff
// it contains a refined edge, an edge whose midpoint is a corner of C (the
// ancestors of an edge's diamond inside the cube are exactly the faces that
// contain the edge, triangulate.h); with every_cube_centre, every cube's
// own 0-diamond is refined as well (TriangulateOptions::
// refine_every_cube_centre). A diamond is identified by its centre, the
// face's centre.
//
// The refined diamonds are NOT the vertices of Sigma_h that are not corners
// of C: a refined edge's (d-1)-diamond is centred at the edge's midpoint,
// which is a corner of C by definition (that is the refinement test), and a
// refined face whose neighbour across it is finer is centred at a corner of
// C too. So both counts are given; the second, new_vertices, satisfies
//   V(Triangulate(C)) = corners + new_vertices.
#ifndef DIAMESH_CORE_BISECTION_REFINED_DIAMONDS_H_
#define DIAMESH_CORE_BISECTION_REFINED_DIAMONDS_H_

#include <cstdint>

#include "core/grid/cube_mesh.h"

namespace diamesh {

struct RefinedDiamonds {
  int64_t refined = 0;       // distinct centres of refined faces
  int64_t new_vertices = 0;  // of those, the ones that are not corners of C
  int64_t corners = 0;       // distinct corners of C: V(C)
};

// [in] mesh: a valid, edge-balanced, non-empty mesh (as Triangulate takes).
// [in] every_cube_centre: as TriangulateOptions::refine_every_cube_centre.
// d 4^(d-1) hash insertions per cube: for reports and tests, not a fast path.
RefinedDiamonds CountRefinedInCubes(const CubeMesh& mesh, bool every_cube_centre);

}  // namespace diamesh

#endif  // DIAMESH_CORE_BISECTION_REFINED_DIAMONDS_H_
