// Algorithm 1 (CACHEVERTICES): a hash index of the corner vertices of a
// nested hypercubic mesh, so that Algorithm 2 finds a cube's refined edges by
// looking up their midpoints in O(1) instead of searching for neighbours.
#ifndef DIAMESH_CORE_CUBES_VERTEX_CACHE_H_
#define DIAMESH_CORE_CUBES_VERTEX_CACHE_H_

#include <cstdint>

#include "absl/container/flat_hash_map.h"
#include "core/grid/cube_mesh.h"

namespace diamesh {

class VertexCache {
 public:
  // [in] mesh: a valid mesh; grid >= MaxLevelOf(mesh), grid <= MaxGridLevel.
  // Indexes every cube corner on the vertex grid of level grid. Each corner
  // gets the index of its first appearance (cube order, corner order).
  static VertexCache Build(const CubeMesh& mesh, int grid);

  int dim() const { return dim_; }
  int grid() const { return grid_; }
  size_t size() const { return index_.size(); }

  // The index of the corner with packed key PackPoint(d, p), or -1.
  int64_t Find(uint64_t key) const {
    auto it = index_.find(key);
    return it == index_.end() ? -1 : static_cast<int64_t>(it->second);
  }
  bool Contains(uint64_t key) const { return index_.contains(key); }
  // Starts loading the slot of key into the cache, for a lookup soon.
  void Prefetch(uint64_t key) const { index_.prefetch(key); }

  // The corners in index order.
  const std::vector<uint64_t>& keys() const { return keys_; }

 private:
  int dim_ = 0;
  int grid_ = 0;
  absl::flat_hash_map<uint64_t, uint32_t> index_;
  std::vector<uint64_t> keys_;
};

}  // namespace diamesh

#endif  // DIAMESH_CORE_CUBES_VERTEX_CACHE_H_
