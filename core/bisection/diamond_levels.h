// Per-simplex "level" cell data for a mesh made of diamonds' simplices, such
// as DecodeToMesh's, which knows each simplex's diamond class but not the
// cube that holds it: the level of the diamond's cube.
//
// Against Triangulate's levels (the level of the cube of C that holds the
// simplex) on the same Sigma_h: equal, except for the class-0 simplices
// that Algorithm 2 makes by refining an edge's diamond inside a cube, whose
// diamond is a child cube one level finer. From the simplex alone those
// cannot be told apart from the Kuhn simplices of a cube of that finer
// level, so no function of the mesh gives Triangulate's levels.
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
