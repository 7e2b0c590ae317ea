// A simplicial mesh whose vertices are real points, not grid points: what
// an exact cut of a grid mesh (core/surface/axis_slice.h) leaves.
#ifndef DIAMESH_CORE_GRID_POINT_MESH_H_
#define DIAMESH_CORE_GRID_POINT_MESH_H_

#include <cstddef>
#include <cstdint>
#include <vector>

namespace diamesh {

// Vertex v is points[v*dim .. v*dim+dim) (in [0,1]^dim). Cell t has the
// vertex indices cells[t*(dim+1) .. t*(dim+1)+dim], positively oriented.
// Optional per-cell and per-vertex data (empty when absent): the level and
// diamond class of the simplex each cell was cut from, and a value per
// vertex.
struct PointMesh {
  int dim = 0;
  std::vector<double> points;
  std::vector<uint32_t> cells;
  std::vector<uint8_t> level;
  std::vector<uint8_t> diamond_class;
  std::vector<float> values;

  size_t num_points() const { return dim ? points.size() / dim : 0; }
  size_t num_cells() const { return cells.size() / (dim + 1); }
};

}  // namespace diamesh

#endif  // DIAMESH_CORE_GRID_POINT_MESH_H_
