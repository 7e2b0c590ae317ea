#include "core/vertex_cache.h"

namespace diamesh {

VertexCache VertexCache::Build(const CubeMesh& mesh, int grid) {
  VertexCache cache;
  cache.dim_ = mesh.dim;
  cache.grid_ = grid;
  const int d = mesh.dim;
  // Roughly one corner per cube in a large mesh.
  cache.index_.reserve(mesh.cubes.size() + (size_t{1} << d));
  for (const Cube& c : mesh.cubes) {
    for (unsigned j = 0; j < (1u << d); ++j) {
      const uint64_t key = PackPoint(d, CubeCorner(d, grid, c, j));
      auto [it, inserted] =
          cache.index_.try_emplace(key, static_cast<uint32_t>(cache.keys_.size()));
      if (inserted) cache.keys_.push_back(key);
    }
  }
  return cache;
}

}  // namespace diamesh
