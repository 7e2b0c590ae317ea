// Per-simplex "level" cell data for a mesh made of diamonds' simplices that
// has diamond classes but no levels (a hierarchy's mesh): the level of the
// diamond's cube, SimplexMesh::level's meaning, the one Triangulate and the
// decoder give.
#ifndef DIAMESH_CORE_BISECTION_DIAMOND_LEVELS_H_
#define DIAMESH_CORE_BISECTION_DIAMOND_LEVELS_H_

#include "core/grid/simplex_mesh.h"

namespace diamesh {

// Sets mesh.level (one entry per simplex) to the level of the cube of side
// 2^(scale+1) that holds each simplex, Diamond::cube_level() of its
// diamond. That is the level for which d! times the simplex's volume is
// side^d / 2^class, side = 2^(grid - level). The diamond is found from the simplex alone: it
// is centred at the midpoint of the spine, {vertex 0, vertex d - class}.
// [in] mesh: simplices in the vertex order of diamond.h (the spine's ends
// in either order) with diamond_class filled. A simplex whose spine
// midpoint is no diamond's centre, which such a mesh does not have, gets
// level 0.
void FillDiamondLevels(SimplexMesh& mesh);

}  // namespace diamesh

#endif  // DIAMESH_CORE_BISECTION_DIAMOND_LEVELS_H_
