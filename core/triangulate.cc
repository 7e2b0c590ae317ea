#include "core/triangulate.h"

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"
#include "core/balance.h"
#include "core/cube_template.h"
#include "core/vertex_cache.h"

namespace diamesh {

absl::StatusOr<SimplexMesh> Triangulate(const CubeMesh& mesh,
                                        const TriangulateOptions& options) {
  if (options.validate) {
    if (absl::Status st = ValidateCubeMesh(mesh); !st.ok()) return st;
    if (auto bad = FindUnbalancedPair(mesh, Connectivity::kEdge)) {
      return absl::InvalidArgumentError(
          absl::StrCat("the mesh is not edge-balanced: ", *bad));
    }
  }
  const int d = mesh.dim;
  const int grid = MaxLevelOf(mesh) + 1;
  const CubeTemplate& tpl = CubeTemplateFor(d);
  const VertexCache cache = VertexCache::Build(mesh, grid);

  SimplexMesh out;
  out.dim = d;
  out.grid = grid;
  const size_t n = mesh.cubes.size();
  out.simplices.reserve(n * Factorial(d) * (d + 1) * 2);
  if (options.cell_data) {
    out.level.reserve(n * Factorial(d) * 2);
    out.diamond_class.reserve(n * Factorial(d) * 2);
  }
  // Vertices that are not cube corners: face centres (shared) and cube
  // centres (unique to their cube).
  std::vector<uint64_t> steiner_keys;
  absl::flat_hash_map<uint64_t, uint32_t> steiner;
  const uint32_t base = static_cast<uint32_t>(cache.size());

  const int np = tpl.num_points;
  std::vector<int64_t> local(np);
  std::vector<uint32_t> stamp(np, 0);
  uint32_t generation = 0;

  for (const Cube& cube : mesh.cubes) {
    ++generation;
    const int s = grid - cube.level - 1;
    const int64_t h = int64_t{1} << s;
    int64_t centre[kMaxDim];
    unsigned flip = 0;
    for (int k = 0; k < d; ++k) {
      centre[k] = (2 * int64_t{cube.pos[k]} + 1) * h;
      flip |= (cube.pos[k] & 1u) << k;
    }
    auto key_of = [&](int idx) {
      Point p{};
      for (int k = 0; k < d; ++k) {
        const int r = ((flip >> k) & 1u) ? -tpl.rho[idx][k] : tpl.rho[idx][k];
        p[k] = static_cast<uint32_t>(centre[k] + h * r);
      }
      return PackPoint(d, p);
    };
    auto vertex_of = [&](int idx) -> uint32_t {
      if (stamp[idx] == generation) return static_cast<uint32_t>(local[idx]);
      stamp[idx] = generation;
      const uint64_t key = key_of(idx);
      uint32_t id;
      if (idx == tpl.centre) {
        id = base + static_cast<uint32_t>(steiner_keys.size());
        steiner_keys.push_back(key);
      } else if (int64_t c = cache.Find(key); c >= 0) {
        id = static_cast<uint32_t>(c);
      } else {
        auto [it, inserted] = steiner.try_emplace(
            key, base + static_cast<uint32_t>(steiner_keys.size()));
        if (inserted) steiner_keys.push_back(key);
        id = it->second;
      }
      local[idx] = id;
      return id;
    };
    auto emit = [&](const CubeTemplate::Group& g) {
      const uint8_t* pts = &tpl.points[size_t{g.first} * (d + 1)];
      for (uint32_t t = 0; t < g.count; ++t) {
        for (int v = 0; v <= d; ++v) out.simplices.push_back(vertex_of(pts[v]));
        pts += d + 1;
      }
      if (options.cell_data) {
        out.level.insert(out.level.end(), g.count, static_cast<uint8_t>(cube.level));
        out.diamond_class.insert(out.diamond_class.end(), g.count,
                                 static_cast<uint8_t>(g.cls));
      }
    };

    LocalSet refined;
    bool any = false;
    for (size_t e = 0; e < tpl.edges.size(); ++e) {
      if (cache.Contains(key_of(tpl.edges[e]))) {
        const LocalSet& add = tpl.faces_containing_edge[e];
        for (int w = 0; w < tpl.words; ++w) refined.w[w] |= add.w[w];
        any = true;
      }
    }
    if (!any && options.refine_every_cube_centre) {
      refined.set(tpl.centre);
      any = true;
    }
    if (!any) {
      emit(tpl.kuhn);
      continue;
    }
    for (const CubeTemplate::Group& g : tpl.groups) {
      if (!refined.test(g.face) && refined.test(g.parent)) emit(g);
    }
  }

  out.coords.resize((size_t{base} + steiner_keys.size()) * d);
  auto unpack = [&](size_t v, uint64_t key) {
    const Point p = UnpackPoint(d, key);
    for (int k = 0; k < d; ++k) out.coords[v * d + k] = p[k];
  };
  for (size_t v = 0; v < base; ++v) unpack(v, cache.keys()[v]);
  for (size_t v = 0; v < steiner_keys.size(); ++v) unpack(base + v, steiner_keys[v]);
  return out;
}

}  // namespace diamesh
