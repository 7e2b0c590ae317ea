// An indexed simplicial mesh on an integer vertex grid.
#ifndef DIAMESH_CORE_GRID_SIMPLEX_MESH_H_
#define DIAMESH_CORE_GRID_SIMPLEX_MESH_H_

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/grid/hypercube.h"

namespace diamesh {

// Vertex v is the point coords[v*dim .. v*dim+dim) / 2^grid. Simplex t has
// the vertex indices simplices[t*(dim+1) .. t*(dim+1)+dim]. Every mesh
// diamesh makes is positively oriented: det(v_1 - v_0, ..., v_d - v_0) > 0.
// When a simplex comes from a diamond, its vertices are in the order of
// Diamond's file comment with the spine's ends possibly swapped (the
// orientation), so its spine is {vertex 0, vertex dim - class}.
struct SimplexMesh {
  int dim = 0;
  int grid = 0;
  std::vector<uint32_t> coords;
  std::vector<uint32_t> simplices;
  // Optional per-simplex cell data (empty when unknown): the simplex's
  // level, and the class of its diamond. The level is that of the cubes of
  // side 2^(scale+1) of its diamond (Diamond::cube_level()), a function of
  // the simplex alone, so a mesh has the same levels however it was made:
  // triangulated, decoded or extracted. In Triangulate's Sigma_h it is the
  // level of the cube of C that holds the simplex, except for the
  // half-size Kuhn simplices that refining an edge inside a cube makes,
  // one level finer. (Meshes not made of diamonds, such as
  // PlantingaVegter's, give the cube's level.)
  std::vector<uint8_t> level;
  std::vector<uint8_t> diamond_class;

  size_t num_vertices() const { return dim ? coords.size() / dim : 0; }
  size_t num_simplices() const { return simplices.size() / (dim + 1); }
  Point vertex(size_t v) const {
    Point p{};
    for (int k = 0; k < dim; ++k) p[k] = coords[v * dim + k];
    return p;
  }
  const uint32_t* simplex(size_t t) const { return &simplices[t * (dim + 1)]; }
};

}  // namespace diamesh

#endif  // DIAMESH_CORE_GRID_SIMPLEX_MESH_H_
