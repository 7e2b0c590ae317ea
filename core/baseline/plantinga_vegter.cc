#include "core/baseline/plantinga_vegter.h"

#include <algorithm>
#include <cstdint>

#include "absl/strings/str_cat.h"
#include "core/cubes/balance.h"
#include "core/util/huge_page_vector.h"
#include "core/util/key_numbering.h"
#include "core/util/radix_sort.h"
#include "core/util/recent_keys.h"

namespace diamesh {
namespace {

using P2 = std::array<int64_t, 2>;

int64_t Orient(const P2& a, const P2& b, const P2& c) {
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

// > 0 when d is strictly inside the circle through a, b, c (any orientation).
int64_t InCircle(const P2& a, const P2& b, const P2& c, const P2& d) {
  auto row = [&](const P2& p) {
    const int64_t x = p[0] - d[0], y = p[1] - d[1];
    return std::array<int64_t, 3>{x, y, x * x + y * y};
  };
  const auto r0 = row(a), r1 = row(b), r2 = row(c);
  const int64_t det = r0[0] * (r1[1] * r2[2] - r1[2] * r2[1]) -
                      r0[1] * (r1[0] * r2[2] - r1[2] * r2[0]) +
                      r0[2] * (r1[0] * r2[1] - r1[1] * r2[0]);
  return Orient(a, b, c) > 0 ? det : -det;
}

// The rule of the header on a convex polygon given counter-clockwise as
// boundary positions.
void DelaunayConvex(const std::vector<int>& poly,
                    std::vector<std::array<int, 3>>& out) {
  const size_t n = poly.size();
  if (n < 3) return;
  auto pt = [](int idx) {
    return P2{kSquareBoundary[idx][0], kSquareBoundary[idx][1]};
  };
  size_t apex = 0;
  for (size_t j = 2; j < n && apex == 0; ++j) {
    // Collinear apexes (on the edge's own side of the square) never occur
    // for j >= 2 unless the polygon has collinear points: skip them.
    if (Orient(pt(poly[0]), pt(poly[1]), pt(poly[j])) == 0) continue;
    bool empty = true;
    for (size_t k = 2; k < n && empty; ++k) {
      if (k != j && InCircle(pt(poly[0]), pt(poly[1]), pt(poly[j]), pt(poly[k])) > 0) {
        empty = false;
      }
    }
    if (empty) apex = j;
  }
  out.push_back({poly[0], poly[1], poly[apex]});
  DelaunayConvex(std::vector<int>(poly.begin() + 1, poly.begin() + apex + 1), out);
  std::vector<int> rest(poly.begin() + apex, poly.end());
  rest.push_back(poly[0]);
  DelaunayConvex(rest, out);
}

std::array<std::vector<std::array<int, 3>>, 16> BuildSquareTable() {
  std::array<std::vector<std::array<int, 3>>, 16> table;
  for (unsigned mask = 0; mask < 16; ++mask) {
    std::vector<int> poly;
    for (int p = 0; p < 8; ++p) {
      if (p % 2 == 0 || ((mask >> (p / 2)) & 1u)) poly.push_back(p);
    }
    DelaunayConvex(poly, table[mask]);
  }
  return table;
}

}  // namespace

const std::vector<std::array<int, 3>>& SquareDelaunay(unsigned midpoint_mask) {
  static const auto* table =
      new std::array<std::vector<std::array<int, 3>>, 16>(BuildSquareTable());
  return (*table)[midpoint_mask & 15u];
}

absl::StatusOr<SimplexMesh> TriangulatePlantingaVegter(const CubeMesh& mesh) {
  if (mesh.dim != 3) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the Plantinga-Vegter triangulation is defined for 3D octrees only, "
        "not d = ", mesh.dim));
  }
  if (absl::Status st = ValidateCubeMesh(mesh); !st.ok()) return st;
  if (auto bad = FindUnbalancedPair(mesh, Connectivity::kEdge)) {
    return absl::InvalidArgumentError(
        absl::StrCat("the mesh is not edge-balanced: ", *bad));
  }
  constexpr int d = 3;
  const int grid = MaxLevelOf(mesh) + 1;
  const size_t n = mesh.cubes.size();
  // Points are keyed by grid + 1 bits per axis (x lowest), which sorts them
  // like PackPoint and in few radix passes.
  const int bits = grid + 1;
  const int key_bits = d * bits;
  auto key_of = [bits](uint64_t x, uint64_t y, uint64_t z) {
    return x | y << bits | z << (2 * bits);
  };

  // The vertices of C, every cube corner, sorted. A corner's cubes are
  // mostly near each other in Morton order, so a cache of recent keys drops
  // most repeats before the sort (as in Triangulate).
  std::vector<uint64_t> vertices;
  {
    std::vector<uint64_t> corners;
    ReserveOnHugePages(corners, 2 * n + 8);
    RecentKeys<uint64_t> recent;
    recent.Reset(2 * n, ~uint64_t{0});
    for (const Cube& cube : mesh.cubes) {
      const uint32_t side = uint32_t{1} << (grid - cube.level);
      const Point low = CubeCorner(d, grid, cube, 0);
      for (unsigned j = 0; j < 8; ++j) {
        const uint64_t key = key_of(low[0] + (j & 1) * side, low[1] + ((j >> 1) & 1) * side,
                                    low[2] + ((j >> 2) & 1) * side);
        uint64_t& seen = recent.Slot(key);
        if (seen == key) continue;
        seen = key;
        corners.push_back(key);
      }
    }
    vertices = SortedDistinctKeys(std::move(corners), key_bits);
  }
  constexpr uint32_t kAbsent = kAliasFlag - 1;
  if (vertices.size() + n >= kAbsent) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "the octree is too large for the Plantinga-Vegter triangulation: ", vertices.size(),
        " corners and ", n, " cubes (limit 2^31 - 1 vertices)"));
  }

  // Looks up points by sorting instead of probing a hash index (whose
  // probes miss the cache once the octree outgrows it): the caller lists
  // each query slot's key with Add, then Resolve sorts the keys and merges
  // them with the sorted vertices, leaving in ids[slot] the vertex index
  // or kAbsent. Repeats of recent keys only alias their first slot.
  struct Lookup {
    std::vector<uint32_t> ids;
    std::vector<KeyValue> items, scratch;
    RecentKeys<KeyValue> recent;
  };
  auto begin_lookup = [&](Lookup& q, size_t expected) {
    q.ids.clear();
    q.items.clear();
    ReserveOnHugePages(q.ids, expected);
    ReserveOnHugePages(q.items, expected / 2);
    q.recent.Reset(expected / 4, KeyValue{~uint64_t{0}, 0});
  };
  auto add = [&](Lookup& q, uint64_t key) {
    const uint32_t slot = static_cast<uint32_t>(q.ids.size());
    q.ids.push_back(0);
    if (!AliasRecentRepeat(q.recent, key, slot, q.ids.back())) q.items.push_back({key, slot});
  };
  auto resolve = [&](Lookup& q) -> absl::Status {
    if (q.ids.size() >= kAliasFlag) {
      return absl::ResourceExhaustedError(absl::StrCat(
          "the octree is too large for the Plantinga-Vegter triangulation: ", q.ids.size(),
          " point lookups (limit 2^31)"));
    }
    ReserveOnHugePages(q.scratch, q.items.size());
    q.scratch.resize(q.items.size());
    LookUpSortedKeys(q.items.data(), q.scratch.data(), q.items.size(), key_bits, vertices,
                     kAbsent, q.ids.data());
    for (uint32_t& id : q.ids) id = ResolveAlias(q.ids.data(), id);
    return absl::OkStatus();
  };

  // Each cube's 3 x 3 x 3 points ((x, y, z) at x + 3y + 9z) but its centre.
  // Cube corners are even on this grid, so a cube with an odd half side h
  // (the finest level) has only its corners on vertices.
  auto for_each_lattice_point = [&](const Point& low, uint32_t h, auto&& f) {
    const bool all = h % 2 == 0;
    for (uint32_t z = 0; z < 3; ++z) {
      for (uint32_t y = 0; y < 3; ++y) {
        for (uint32_t x = 0; x < 3; ++x) {
          const bool corner = x != 1 && y != 1 && z != 1;
          if ((x == 1 && y == 1 && z == 1) || (!all && !corner)) continue;
          f(x + 3 * y + 9 * z, key_of(low[0] + x * h, low[1] + y * h, low[2] + z * h));
        }
      }
    }
  };
  Lookup lattice;
  begin_lookup(lattice, 16 * n);
  for (const Cube& cube : mesh.cubes) {
    const uint32_t h = (uint32_t{1} << (grid - cube.level)) / 2;
    for_each_lattice_point(CubeCorner(d, grid, cube, 0), h,
                           [&](int, uint64_t key) { add(lattice, key); });
  }
  if (absl::Status st = resolve(lattice); !st.ok()) return st;

  // A face whose centre is a vertex (the neighbour across it is refined)
  // splits into its 4 sub-squares, the neighbour's faces; their edge
  // midpoints are the face's 12 points at quarter positions (qu, qv) in
  // 0..4 with exactly one of the two odd. (In an edge-balanced octree no
  // other vertex of C lies on a face: the sub-squares' centres are not.)
  // The faces are (axis a, upper) in the order of the emission below.
  struct Face {
    int u, v;
  };
  const Face faces[3] = {{1, 2}, {0, 2}, {0, 1}};
  auto face_lattice = [&](int a, int upper, int iu, int iv) {
    int at[3];
    at[a] = 2 * upper;
    at[faces[a].u] = iu;
    at[faces[a].v] = iv;
    return at[0] + 3 * at[1] + 9 * at[2];
  };
  int quarter_index[5][5];
  {
    int q = 0;
    for (int qv = 0; qv < 5; ++qv) {
      for (int qu = 0; qu < 5; ++qu) quarter_index[qu][qv] = (qu % 2) != (qv % 2) ? q++ : -1;
    }
  }
  // Pass over the cubes to list the split faces' quarter points; the
  // emission pass walks them in the same order.
  // [out] out: a cube's 27 vertex indices (kAbsent off vertices), from its
  // lattice lookups from slot on (in for_each_lattice_point's order).
  // Returns the number of slots the cube used.
  auto cube_lattice = [&](size_t slot, const Point& low, uint32_t h, uint32_t out[27]) {
    std::fill_n(out, 27, kAbsent);
    size_t used = 0;
    for_each_lattice_point(low, h, [&](int idx, uint64_t) { out[idx] = lattice.ids[slot + used++]; });
    return used;
  };
  Lookup quarter;
  begin_lookup(quarter, n);
  {
    size_t slot = 0;
    uint32_t ids[27];
    for (const Cube& cube : mesh.cubes) {
      const uint32_t side = uint32_t{1} << (grid - cube.level);
      const uint32_t h = side / 2;
      const Point low = CubeCorner(d, grid, cube, 0);
      slot += cube_lattice(slot, low, h, ids);
      // Quarter points are odd when h / 2 is: then none is a vertex.
      if (h % 4 != 0) continue;
      for (int a = 0; a < d; ++a) {
        for (int upper = 0; upper < 2; ++upper) {
          if (ids[face_lattice(a, upper, 1, 1)] == kAbsent) continue;
          for (int qv = 0; qv < 5; ++qv) {
            for (int qu = 0; qu < 5; ++qu) {
              if (quarter_index[qu][qv] < 0) continue;
              uint64_t p[3] = {low[0], low[1], low[2]};
              p[a] += upper * side;
              p[faces[a].u] += qu * (h / 2);
              p[faces[a].v] += qv * (h / 2);
              add(quarter, key_of(p[0], p[1], p[2]));
            }
          }
        }
      }
    }
  }
  if (absl::Status st = resolve(quarter); !st.ok()) return st;

  SimplexMesh out;
  out.dim = d;
  out.grid = grid;
  ReserveOnHugePages(out.simplices, n * 16 * 4);
  ReserveOnHugePages(out.level, n * 16);
  const uint32_t base = static_cast<uint32_t>(vertices.size());
  // One square's triangles from its 8 boundary points (kSquareBoundary
  // order), as tetrahedra (centre, triangle), flipped when flip so that
  // they are positively oriented.
  auto emit_square = [&](const uint32_t index[8], uint32_t centre, bool flip, uint8_t level) {
    unsigned mask = 0;
    for (int m = 0; m < 4; ++m) {
      if (index[2 * m + 1] != kAbsent) mask |= 1u << m;
    }
    for (const auto& tri : SquareDelaunay(mask)) {
      const uint32_t a = index[tri[0]];
      uint32_t b = index[tri[1]];
      uint32_t c = index[tri[2]];
      if (flip) std::swap(b, c);
      out.simplices.insert(out.simplices.end(), {centre, a, b, c});
      out.level.push_back(level);
    }
  };
  size_t slot = 0, quarter_slot = 0;
  uint32_t ids[27];
  for (size_t i = 0; i < n; ++i) {
    const Cube& cube = mesh.cubes[i];
    const uint32_t side = uint32_t{1} << (grid - cube.level);
    const uint32_t h = side / 2;
    slot += cube_lattice(slot, CubeCorner(d, grid, cube, 0), h, ids);
    const uint32_t centre = base + static_cast<uint32_t>(i);
    const uint8_t level = static_cast<uint8_t>(cube.level);
    for (int a = 0; a < d; ++a) {
      // A counter-clockwise (u, v) triangle has normal +e_a for a = 0, 2
      // and -e_a for a = 1; the cone is positive when it points outward.
      const int sigma = a == 1 ? -1 : 1;
      for (int upper = 0; upper < 2; ++upper) {
        const int outward = upper ? 1 : -1;
        const bool flip = sigma * outward < 0;
        uint32_t index[8];
        if (ids[face_lattice(a, upper, 1, 1)] == kAbsent) {
          for (int pos = 0; pos < 8; ++pos) {
            index[pos] = ids[face_lattice(a, upper, kSquareBoundary[pos][0], kSquareBoundary[pos][1])];
          }
          emit_square(index, centre, flip, level);
          continue;
        }
        // Split: the 4 sub-squares in (u, v) order, from the face's 5 x 5
        // points (even-even: the face's 3 x 3; one odd: quarter points).
        const bool quarters = h % 4 == 0;
        for (int j = 0; j < 4; ++j) {
          const int ou = 2 * (j & 1), ov = 2 * ((j >> 1) & 1);
          for (int pos = 0; pos < 8; ++pos) {
            const int qu = ou + kSquareBoundary[pos][0], qv = ov + kSquareBoundary[pos][1];
            index[pos] = qu % 2 == 0 && qv % 2 == 0
                             ? ids[face_lattice(a, upper, qu / 2, qv / 2)]
                             : quarters ? quarter.ids[quarter_slot + quarter_index[qu][qv]]
                                        : kAbsent;
          }
          emit_square(index, centre, flip, level);
        }
        if (quarters) quarter_slot += 12;
      }
    }
  }

  ReserveOnHugePages(out.coords, (size_t{base} + n) * d);
  out.coords.resize((size_t{base} + n) * d);
  const uint64_t field = (uint64_t{1} << bits) - 1;
  for (size_t v = 0; v < vertices.size(); ++v) {
    for (int k = 0; k < d; ++k) {
      out.coords[v * d + k] = static_cast<uint32_t>((vertices[v] >> (bits * k)) & field);
    }
  }
  for (size_t i = 0; i < n; ++i) {
    const Cube& cube = mesh.cubes[i];
    const uint32_t half = (uint32_t{1} << (grid - cube.level)) / 2;
    const Point low = CubeCorner(d, grid, cube, 0);
    for (int k = 0; k < d; ++k) out.coords[(size_t{base} + i) * d + k] = low[k] + half;
  }
  return out;
}

}  // namespace diamesh
