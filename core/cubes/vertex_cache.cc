#include "core/cubes/vertex_cache.h"

namespace diamesh {

VertexCache VertexCache::Build(const CubeMesh& mesh, int grid) {
  VertexCache cache;
  cache.dim_ = mesh.dim;
  cache.grid_ = grid;
  const int d = mesh.dim;
  // Adaptive meshes have up to about two corners per cube.
  cache.index_.reserve(2 * mesh.cubes.size() + (size_t{1} << d));
  cache.keys_.reserve(2 * mesh.cubes.size() + (size_t{1} << d));
  // Inserts miss the cache: a cube's corners are prefetched kAhead cubes
  // before they are inserted.
  constexpr size_t kAhead = 8;
  const unsigned corners = 1u << d;
  const size_t n = mesh.cubes.size();
  std::vector<uint64_t> keys(kAhead * corners);
  auto prepare = [&](size_t i) {
    uint64_t* k = &keys[(i % kAhead) * corners];
    for (unsigned j = 0; j < corners; ++j) {
      k[j] = PackPoint(d, CubeCorner(d, grid, mesh.cubes[i], j));
      cache.index_.prefetch(k[j]);
    }
  };
  for (size_t i = 0; i < std::min(n, kAhead); ++i) prepare(i);
  for (size_t i = 0; i < n; ++i) {
    const uint64_t* k = &keys[(i % kAhead) * corners];
    for (unsigned j = 0; j < corners; ++j) {
      auto [it, inserted] =
          cache.index_.try_emplace(k[j], static_cast<uint32_t>(cache.keys_.size()));
      if (inserted) cache.keys_.push_back(k[j]);
    }
    if (i + kAhead < n) prepare(i + kAhead);
  }
  return cache;
}

}  // namespace diamesh
