#include "core/bisection/triangulate.h"

#include <algorithm>
#include <array>
#include <bit>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"
#include "core/bisection/cube_template.h"
#include "core/cubes/balance.h"
#include "core/util/huge_page_vector.h"
#include "core/util/key_numbering.h"
#include "core/util/radix_sort.h"
#include "core/util/recent_keys.h"

namespace diamesh {
namespace {

// Whether an edge's midpoint is a vertex of the mesh (Algorithm 2, line 7)
// is answered from the split tree nodes instead of a hash of all corners:
// the midpoint of an edge e of a level-l leaf is a corner of some leaf iff
// one of the level-l cells around e is split (the leaves with that corner
// are finer than l, inside those cells; a split cell's two children along
// e have it as a corner). The split cells are kept per level as 64-bit
// masks over aligned blocks of 64 Morton codes: a cube's neighbours mostly
// share its block, so the tables are small (about n / (2^d - 1) bits plus
// a key per block) and their lookups hit the cache at any mesh size.
class SplitNodes {
 public:
  SplitNodes(const CubeMesh& mesh, int max_level)
      : d_(mesh.dim), blocks_(std::max(max_level, 1)), memo_(blocks_.size()) {
    for (int l = 0; l < max_level; ++l) masks_.emplace_back(d_, l);
    for (const Cube& c : mesh.cubes) {
      uint64_t code = MortonEncode(d_, c.level, c.pos);
      for (int l = c.level; l > 0; --l) {
        code >>= d_;
        uint64_t& mask = blocks_[l - 1][code >> 6];
        const uint64_t bit = uint64_t{1} << (code & 63);
        if (mask & bit) break;  // ancestors present
        mask |= bit;
      }
    }
  }
  bool Empty(int level) const {
    return level >= static_cast<int>(blocks_.size()) || blocks_[level].empty();
  }
  // Goes through a small per-level memo of recent blocks, since the
  // neighbours of consecutive cubes share a few blocks.
  bool Contains(int level, uint64_t code) {
    const uint64_t block = code >> 6;
    Memo& m = memo_[level][block & (kMemo - 1)];
    if (m.block != block) {
      const auto it = blocks_[level].find(block);
      m = {block, it == blocks_[level].end() ? 0 : it->second};
    }
    return (m.mask >> (code & 63)) & 1u;
  }
  const uint64_t* AxisMasks(int level) const { return masks_[level].axis; }

 private:
  struct Masks {
    uint64_t axis[kMaxDim] = {};
    Masks(int d, int level) {
      for (int k = 0; k < d; ++k) {
        for (int b = 0; b < level; ++b) axis[k] |= uint64_t{1} << (b * d + k);
      }
    }
  };
  struct Memo {
    uint64_t block = ~uint64_t{0};  // no block has this code
    uint64_t mask = 0;
  };
  static constexpr size_t kMemo = 16;
  int d_;
  std::vector<absl::flat_hash_map<uint64_t, uint64_t>> blocks_;
  std::vector<std::array<Memo, kMemo>> memo_;
  std::vector<Masks> masks_;
};

// Per dimension: for each canonical edge, the canonical neighbour offsets
// (as local point indices) of the level-l cells around it, other than the
// cube itself; and the offsets that matter at all.
struct EdgeNeighbourhood {
  std::vector<LocalSet> around;  // per entry of CubeTemplate::edges
  std::vector<int> offsets;      // union of around
};

EdgeNeighbourhood EdgeNeighbourhoodFor(const CubeTemplate& tpl) {
  const int d = tpl.dim;
  EdgeNeighbourhood nb;
  LocalSet all;
  for (int e : tpl.edges) {
    LocalSet set;
    for (int w = 0; w < tpl.num_points; ++w) {
      if (w == tpl.centre) continue;
      bool ok = true;
      for (int k = 0; k < d && ok; ++k) {
        const int rw = tpl.rho[w][k], re = tpl.rho[e][k];
        ok = re == 0 ? rw == 0 : (rw == 0 || rw == re);
      }
      if (ok) {
        set.set(w);
        all.set(w);
      }
    }
    nb.around.push_back(set);
  }
  for (int w = 0; w < tpl.num_points; ++w) {
    if (all.test(w)) nb.offsets.push_back(w);
  }
  return nb;
}

// The refined faces of a cube (a LocalSet, canonical orientation).
void RefinedFaces(const CubeTemplate& tpl, const EdgeNeighbourhood& nb, SplitNodes& split,
                  const Cube& cube, uint64_t code, bool refine_centre, uint64_t* refined) {
  const int d = tpl.dim;
  const int words = tpl.words;
  bool any = false;
  if (!split.Empty(cube.level)) {
    // Neighbour codes by dilated arithmetic on the cube's Morton code.
    const uint64_t* axis = split.AxisMasks(cube.level);
    uint64_t minus[kMaxDim], plus[kMaxDim];
    bool has_minus[kMaxDim], has_plus[kMaxDim];
    for (int k = 0; k < d; ++k) {
      const uint64_t m = axis[k], cb = code & m;
      has_minus[k] = cb != 0;
      has_plus[k] = cb != m;
      minus[k] = (cb - (uint64_t{1} << k)) & m;
      plus[k] = ((cb | ~m) + (uint64_t{1} << k)) & m;
    }
    const unsigned flip = [&] {
      unsigned f = 0;
      for (int k = 0; k < d; ++k) f |= (cube.pos[k] & 1u) << k;
      return f;
    }();
    LocalSet split_nb;
    for (int w : nb.offsets) {
      uint64_t q = code;
      bool inside = true;
      for (int k = 0; k < d && inside; ++k) {
        int r = tpl.rho[w][k];
        if (r == 0) continue;
        if ((flip >> k) & 1u) r = -r;
        if (r < 0) {
          inside = has_minus[k];
          q = (q & ~axis[k]) | minus[k];
        } else {
          inside = has_plus[k];
          q = (q & ~axis[k]) | plus[k];
        }
      }
      if (inside && split.Contains(cube.level, q)) split_nb.set(w);
    }
    for (size_t e = 0; e < tpl.edges.size(); ++e) {
      bool hit = false;
      for (int w = 0; w < words; ++w) hit = hit || (split_nb.w[w] & nb.around[e].w[w]);
      if (hit) {
        for (int w = 0; w < words; ++w) refined[w] |= tpl.faces_containing_edge[e].w[w];
        any = true;
      }
    }
  }
  if (!any && refine_centre) refined[tpl.centre >> 6] |= uint64_t{1} << (tpl.centre & 63);
}

// [out] dst[s * W + t] = ids[pts[s * W + t]] for the count simplices of W
// vertices each: a group's template points mapped to the cube's vertex ids.
template <int W>
void CopyVertexIds(const uint16_t* pts, const uint32_t* ids, uint32_t count, uint32_t* dst) {
  for (uint32_t s = 0; s < count; ++s, pts += W, dst += W) {
    for (int t = 0; t < W; ++t) dst[t] = ids[pts[t]];
  }
}

}  // namespace

absl::StatusOr<SimplexMesh> Triangulate(const CubeMesh& mesh,
                                        const TriangulateOptions& options) {
  SimplexMesh out;
  Triangulator t;
  if (absl::Status st = t.Run(mesh, options, out); !st.ok()) return st;
  return out;
}

namespace {

// Run's checks of its input; the vertex grid level it uses.
absl::StatusOr<int> CheckedGrid(const CubeMesh& mesh, const TriangulateOptions& options) {
  if (options.validate) {
    if (absl::Status st = ValidateCubeMesh(mesh); !st.ok()) return st;
    if (auto bad = FindUnbalancedPair(mesh, Connectivity::kEdge)) {
      return absl::InvalidArgumentError(
          absl::StrCat("the mesh is not edge-balanced: ", *bad));
    }
  }
  const int max_level = MaxLevelOf(mesh);
  const int grid = options.grid == 0 ? max_level + 1 : options.grid;
  if (grid <= max_level || grid > MaxGridLevel(mesh.dim)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "grid level ", grid, " is outside [", max_level + 1, ", ", MaxGridLevel(mesh.dim), "]"));
  }
  return grid;
}

}  // namespace

absl::Status Triangulator::ForEachRefinedFaces(
    const CubeMesh& mesh, const TriangulateOptions& options,
    const std::function<void(size_t, const uint64_t*)>& fn, int* grid) {
  absl::StatusOr<int> g = CheckedGrid(mesh, options);
  if (!g.ok()) return g.status();
  *grid = *g;
  const int d = mesh.dim;
  const CubeTemplate& tpl = CubeTemplateFor(d);
  const EdgeNeighbourhood nb = EdgeNeighbourhoodFor(tpl);
  SplitNodes split(mesh, MaxLevelOf(mesh));
  for (size_t i = 0; i < mesh.cubes.size(); ++i) {
    const Cube& cube = mesh.cubes[i];
    LocalSet refined;
    RefinedFaces(tpl, nb, split, cube, MortonEncode(d, cube.level, cube.pos),
                 options.refine_every_cube_centre, refined.w.data());
    fn(i, refined.w.data());
  }
  return absl::OkStatus();
}

absl::Status Triangulator::Run(const CubeMesh& mesh, const TriangulateOptions& options,
                               SimplexMesh& out) {
  absl::StatusOr<int> checked_grid = CheckedGrid(mesh, options);
  if (!checked_grid.ok()) return checked_grid.status();
  const int grid = *checked_grid;
  const int d = mesh.dim;
  const int max_level = MaxLevelOf(mesh);
  const CubeTemplate& tpl = CubeTemplateFor(d);
  const EdgeNeighbourhood nb = EdgeNeighbourhoodFor(tpl);
  SplitNodes split(mesh, max_level);
  const size_t n = mesh.cubes.size();
  const int words = tpl.words;
  const int width = d + 1;
  // Vertex keys pack grid+1 bits per axis, so they sort in few passes.
  const int bits = grid + 1;

  LocalSet corners;
  for (unsigned j = 0; j < (1u << d); ++j) {
    int idx = 0, mul = 1;
    for (int k = 0; k < d; ++k) {
      idx += (((j >> k) & 1u) ? 2 : 0) * mul;
      mul *= 3;
    }
    corners.set(idx);
  }

  // Pass 1: each cube's refined faces, simplex count, and the local points
  // it uses other than its centre (the corners and refined face centres).
  refined_words_.Grow(n * words);
  uint64_t* const refined_words = refined_words_.data();
  std::fill_n(refined_words, n * words, 0);
  // The passes below go through the cubes in order, so running sums give
  // each cube's first simplex and first point slot: no per-cube offsets.
  size_t total = 0, num_slots = 0;
  size_t refined_cubes = 0;
  for (size_t i = 0; i < n; ++i) {
    const Cube& cube = mesh.cubes[i];
    uint64_t* refined = &refined_words[i * words];
    RefinedFaces(tpl, nb, split, cube, MortonEncode(d, cube.level, cube.pos),
                 options.refine_every_cube_centre, refined);
    int64_t count = Factorial(d);
    int points = 0;
    const bool centre = (refined[tpl.centre >> 6] >> (tpl.centre & 63)) & 1u;
    for (int w = 0; w < words; ++w) {
      points += std::popcount(refined[w] | corners.w[w]);
      if (centre) {
        for (size_t c = 0; c < tpl.weight_masks.size(); ++c) {
          count += std::popcount(refined[w] & tpl.weight_masks[c].w[w]) * tpl.weights[c];
        }
      }
    }
    refined_cubes += centre;
    total += static_cast<size_t>(count);
    num_slots += static_cast<size_t>(points - centre);
  }

  // Vertex numbering by sorting the keys of every used local point: shared
  // points get one index, in key order. Cube centres follow, one per
  // refined cube. A point's cubes are mostly near each other in Morton
  // order, so a small cache of recent keys finds most repeats: a repeat
  // only records its first slot (flagged) in ids, and the sort, whose
  // passes miss the cache at large sizes, sees about a fifth of the slots
  // (3D sphere meshes). Repeats the cache misses are merged by the sort.
  if (num_slots >= kAliasFlag) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "the mesh is too large to triangulate: ", num_slots, " cube points (limit 2^31)"));
  }
  items_.Grow(num_slots);
  ids_.Grow(num_slots);
  KeyValue* const items = items_.data();
  uint32_t* const ids = ids_.data();
  // About one slot in seven is a distinct point (3D sphere meshes): a
  // table sized for a quarter of the slots keeps the hit rate (measured
  // the same as for all of them) and touches fewer fresh pages.
  recent_.Reset(num_slots / 4, KeyValue{~uint64_t{0}, 0});
  size_t num_items = 0;
  uint32_t slot = 0;
  for (size_t i = 0; i < n; ++i) {
    const CubeFrame frame = CubeFrameOf(d, grid, mesh.cubes[i], bits);
    const uint64_t* refined = &refined_words[i * words];
    for (int w = 0; w < words; ++w) {
      uint64_t set = refined[w] | corners.w[w];
      if (w == (tpl.centre >> 6)) set &= ~(uint64_t{1} << (tpl.centre & 63));
      for (; set != 0; set &= set - 1, ++slot) {
        const uint64_t key = frame.Key(tpl.rho[w * 64 + std::countr_zero(set)], d);
        if (!AliasRecentRepeat(recent_, key, slot, ids[slot])) items[num_items++] = {key, slot};
      }
    }
  }
  scratch_.Grow(num_items);
  std::vector<uint64_t>& vertex_keys = vertex_keys_;
  vertex_keys.clear();
  ReserveOnHugePages(vertex_keys, num_items);  // at most one distinct key per item
  NumberDistinctKeys(items, scratch_.data(), num_items, d * bits, ids, vertex_keys);
  const size_t shared_vertices = vertex_keys.size();

  out.dim = d;
  out.grid = grid;
  out.simplices.clear();
  out.level.clear();
  out.diamond_class.clear();
  out.coords.clear();
  ReserveOnHugePages(out.simplices, total * width);
  out.simplices.resize(total * width);
  if (options.cell_data) {
    ReserveOnHugePages(out.level, total);
    ReserveOnHugePages(out.diamond_class, total);
    out.level.resize(total);
    out.diamond_class.resize(total);
  }
  ReserveOnHugePages(out.coords, (shared_vertices + refined_cubes) * d);
  out.coords.resize((shared_vertices + refined_cubes) * d);
  const uint64_t field = (uint64_t{1} << bits) - 1;
  for (size_t v = 0; v < shared_vertices; ++v) {
    for (int k = 0; k < d; ++k) {
      out.coords[v * d + k] = static_cast<uint32_t>((vertex_keys[v] >> (bits * k)) & field);
    }
  }

  // Pass 2: emit each cube's groups through its local-point indices.
  std::vector<uint32_t> local(tpl.num_points);
  uint32_t next_centre = static_cast<uint32_t>(shared_vertices);
  size_t slot2 = 0, cursor = 0;
  for (size_t i = 0; i < n; ++i) {
    const Cube& cube = mesh.cubes[i];
    const uint64_t* refined = &refined_words[i * words];
    const uint16_t* const points = tpl.PointsFor(cube).data();
    for (int w = 0; w < words; ++w) {
      uint64_t set = refined[w] | corners.w[w];
      if (w == (tpl.centre >> 6)) set &= ~(uint64_t{1} << (tpl.centre & 63));
      for (; set != 0; set &= set - 1, ++slot2) {
        local[w * 64 + std::countr_zero(set)] = ResolveAlias(ids, ids[slot2]);
      }
    }
    auto emit = [&](const CubeTemplate::Group& g) {
      // Locals, not g's fields: the stores through dst could alias them,
      // which made the compiler reload the bound on every index.
      const uint32_t count = g.count, indices = count * width;
      const uint16_t* pts = points + size_t{g.first} * width;
      const uint32_t* ids_of = local.data();
      uint32_t* dst = &out.simplices[cursor * width];
      switch (width) {  // a constant width unrolls each simplex's copy
        case 3: CopyVertexIds<3>(pts, ids_of, count, dst); break;
        case 4: CopyVertexIds<4>(pts, ids_of, count, dst); break;
        case 5: CopyVertexIds<5>(pts, ids_of, count, dst); break;
        default:
          for (uint32_t t = 0; t < indices; ++t) dst[t] = ids_of[pts[t]];
      }
      if (options.cell_data) {
        std::fill_n(&out.level[cursor], count, static_cast<uint8_t>(cube.level + g.finer));
        std::fill_n(&out.diamond_class[cursor], count, static_cast<uint8_t>(g.cls));
      }
      cursor += count;
    };
    auto is_refined = [&](int idx) { return (refined[idx >> 6] >> (idx & 63)) & 1u; };
    if (!is_refined(tpl.centre)) {
      emit(tpl.kuhn);
      continue;
    }
    const uint32_t centre_id = next_centre++;
    local[tpl.centre] = centre_id;
    const int s = grid - cube.level - 1;
    for (int k = 0; k < d; ++k) {
      out.coords[size_t{centre_id} * d + k] = (2 * cube.pos[k] + 1) << s;
    }
    for (const CubeTemplate::Group& g : tpl.groups) {
      if ((g.face == CubeTemplate::kNever || !is_refined(g.face)) && is_refined(g.parent)) emit(g);
    }
  }
  return absl::OkStatus();
}

}  // namespace diamesh
