#include "core/triangulate.h"

#include <bit>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"
#include "core/balance.h"
#include "core/cube_template.h"
#include "core/huge_page_vector.h"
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
  const int grid = options.grid == 0 ? MaxLevelOf(mesh) + 1 : options.grid;
  if (grid <= MaxLevelOf(mesh) || grid > MaxGridLevel(d)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "grid level ", grid, " is outside [", MaxLevelOf(mesh) + 1, ", ", MaxGridLevel(d), "]"));
  }
  const CubeTemplate& tpl = CubeTemplateFor(d);
  const VertexCache cache = VertexCache::Build(mesh, grid);
  const size_t n = mesh.cubes.size();
  const int num_edges = static_cast<int>(tpl.edges.size());
  const unsigned num_corners = 1u << d;

  SimplexMesh out;
  out.dim = d;
  out.grid = grid;
  // Vertices that are not cube corners: face centres (shared, hashed) and
  // cube centres (unique to their cube, never hashed).
  std::vector<uint64_t> steiner_keys;
  absl::flat_hash_map<uint64_t, uint32_t> steiner;
  steiner_keys.reserve(n);
  steiner.reserve(n / 2);
  const uint32_t base = static_cast<uint32_t>(cache.size());

  const int width = d + 1;
  const int words = tpl.words;

  // Hash lookups miss the cache: keys are computed and prefetched kAhead
  // cubes before they are needed.
  constexpr size_t kAhead = 8;
  std::vector<int> corner_index(num_corners);
  for (unsigned j = 0; j < num_corners; ++j) {
    int idx = 0, mul = 1;
    for (int k = 0; k < d; ++k) {
      idx += (((j >> k) & 1u) ? 2 : 0) * mul;
      mul *= 3;
    }
    corner_index[j] = idx;
  }

  // Pass 1: the refined faces of every cube, and its simplex count, so the
  // output is allocated once and exactly.
  std::vector<uint64_t> refined_words;
  ReserveOnHugePages(refined_words, n * words);
  refined_words.resize(n * words);
  std::vector<size_t> first_simplex(n + 1, 0);
  auto prefetch_edges = [&](size_t i) {
    const CubeFrame f = CubeFrameOf(d, grid, mesh.cubes[i]);
    for (int e = 0; e < num_edges; ++e) cache.Prefetch(f.Key(tpl.rho[tpl.edges[e]], d));
  };
  for (size_t i = 0; i < std::min(n, kAhead); ++i) prefetch_edges(i);
  for (size_t i = 0; i < n; ++i) {
    if (i + kAhead < n) prefetch_edges(i + kAhead);
    const CubeFrame f = CubeFrameOf(d, grid, mesh.cubes[i]);
    uint64_t* refined = &refined_words[i * words];
    bool any = false;
    for (int e = 0; e < num_edges; ++e) {
      if (cache.Contains(f.Key(tpl.rho[tpl.edges[e]], d))) {
        const LocalSet& add = tpl.faces_containing_edge[e];
        for (int w = 0; w < words; ++w) refined[w] |= add.w[w];
        any = true;
      }
    }
    if (!any && options.refine_every_cube_centre) {
      refined[tpl.centre >> 6] |= uint64_t{1} << (tpl.centre & 63);
      any = true;
    }
    int64_t count = Factorial(d);
    if (any) {
      for (int w = 0; w < words; ++w) {
        for (int c = 0; c < static_cast<int>(tpl.weight_masks.size()); ++c) {
          count += std::popcount(refined[w] & tpl.weight_masks[c].w[w]) * tpl.weights[c];
        }
      }
    }
    first_simplex[i + 1] = first_simplex[i] + static_cast<size_t>(count);
  }
  const size_t total = first_simplex[n];
  ReserveOnHugePages(out.simplices, total * width);
  out.simplices.resize(total * width);
  if (options.cell_data) {
    ReserveOnHugePages(out.level, total);
    ReserveOnHugePages(out.diamond_class, total);
    out.level.resize(total);
    out.diamond_class.resize(total);
  }

  // Pass 2: emit, resolving local points to global vertex indices.
  const int np = tpl.num_points;
  std::vector<uint32_t> local(np);
  std::vector<uint32_t> stamp(np, 0);
  uint32_t generation = 0;
  auto prefetch_corners = [&](size_t i) {
    const CubeFrame f = CubeFrameOf(d, grid, mesh.cubes[i]);
    for (unsigned j = 0; j < num_corners; ++j) {
      cache.Prefetch(f.Key(tpl.rho[corner_index[j]], d));
    }
  };
  for (size_t i = 0; i < std::min(n, kAhead); ++i) prefetch_corners(i);
  for (size_t i = 0; i < n; ++i) {
    if (i + kAhead < n) prefetch_corners(i + kAhead);
    const CubeFrame frame = CubeFrameOf(d, grid, mesh.cubes[i]);
    ++generation;
    auto vertex_of = [&](int idx) -> uint32_t {
      if (stamp[idx] == generation) return local[idx];
      stamp[idx] = generation;
      const uint64_t key = frame.Key(tpl.rho[idx], d);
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
    size_t cursor = first_simplex[i];
    auto emit = [&](const CubeTemplate::Group& g) {
      const uint16_t* pts = &tpl.points[size_t{g.first} * width];
      uint32_t* dst = &out.simplices[cursor * width];
      for (uint32_t t = 0; t < g.count * width; ++t) dst[t] = vertex_of(pts[t]);
      if (options.cell_data) {
        std::fill_n(&out.level[cursor], g.count, frame.level);
        std::fill_n(&out.diamond_class[cursor], g.count, static_cast<uint8_t>(g.cls));
      }
      cursor += g.count;
    };
    const uint64_t* rw = &refined_words[i * words];
    auto refined = [&](int idx) { return (rw[idx >> 6] >> (idx & 63)) & 1u; };
    if (first_simplex[i + 1] - first_simplex[i] == static_cast<size_t>(Factorial(d)) &&
        !refined(tpl.centre)) {
      emit(tpl.kuhn);
    } else {
      for (const CubeTemplate::Group& g : tpl.groups) {
        if ((g.face == CubeTemplate::kNever || !refined(g.face)) && refined(g.parent)) emit(g);
      }
    }
  }

  out.coords.resize((size_t{base} + steiner_keys.size()) * d);
  auto unpack = [&](size_t v, uint64_t key) {
    const Point pt = UnpackPoint(d, key);
    for (int k = 0; k < d; ++k) out.coords[v * d + k] = pt[k];
  };
  for (size_t v = 0; v < base; ++v) unpack(v, cache.keys()[v]);
  for (size_t v = 0; v < steiner_keys.size(); ++v) unpack(base + v, steiner_keys[v]);
  return out;
}

}  // namespace diamesh
