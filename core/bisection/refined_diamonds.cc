#include "core/bisection/refined_diamonds.h"

#include "absl/container/flat_hash_set.h"
#include "core/cubes/vertex_cache.h"
#include "core/grid/hypercube.h"

namespace diamesh {

RefinedDiamonds CountRefinedInCubes(const CubeMesh& mesh, bool every_cube_centre) {
  const int d = mesh.dim;
  const int grid = MaxLevelOf(mesh) + 1;
  // Algorithm 1's cache answers "is this point a corner of C?".
  const VertexCache cache = VertexCache::Build(mesh, grid);
  const unsigned full = (1u << d) - 1;
  absl::flat_hash_set<uint64_t> centres;
  for (const Cube& c : mesh.cubes) {
    const int shift = grid - c.level;
    const uint32_t h = uint32_t{1} << shift;
    const uint32_t half = h / 2;
    // The centre of the face with free axes F whose fixed axes sit at the
    // sides selected by j.
    auto centre_of = [&](unsigned F, unsigned j) {
      Point p{};
      for (int k = 0; k < d; ++k) {
        p[k] = (c.pos[k] << shift) + (((j >> k) & 1u) ? h : 0) + (((F >> k) & 1u) ? half : 0);
      }
      return PackPoint(d, p);
    };
    if (every_cube_centre) centres.insert(centre_of(full, 0));
    for (int a = 0; a < d; ++a) {
      const unsigned ea = 1u << a;
      for (unsigned j = 0; j <= full; ++j) {
        if (j & ea) continue;
        if (!cache.Contains(centre_of(ea, j))) continue;  // edge not refined
        // Every face that contains the edge: its free axes are a plus any
        // subset S of the others, its fixed sides those of the edge.
        const unsigned others = full & ~ea;
        for (unsigned S = others;; S = (S - 1) & others) {
          const unsigned F = S | ea;
          centres.insert(centre_of(F, j & ~F));
          if (S == 0) break;
        }
      }
    }
  }
  RefinedDiamonds r;
  r.refined = static_cast<int64_t>(centres.size());
  for (uint64_t key : centres) {
    if (!cache.Contains(key)) ++r.new_vertices;
  }
  r.corners = static_cast<int64_t>(cache.size());
  return r;
}

}  // namespace diamesh
