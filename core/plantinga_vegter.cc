#include "core/plantinga_vegter.h"

#include <algorithm>
#include <cstdint>

#include "absl/strings/str_cat.h"
#include "core/balance.h"
#include "core/vertex_cache.h"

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
  const VertexCache cache = VertexCache::Build(mesh, grid);
  const size_t n = mesh.cubes.size();
  const uint32_t base = static_cast<uint32_t>(cache.size());

  SimplexMesh out;
  out.dim = d;
  out.grid = grid;
  out.simplices.reserve(n * 16 * 4);
  out.level.reserve(n * 16);

  // Triangulates the square at origin with side s (grid units) in the plane
  // of axes u < v, appending the tetrahedra (centre, triangle), flipped
  // when flip, so that they are positively oriented. [in] face: the vertex
  // indices (or -1) of the square's 3 x 3 points, (iu, iv) at iu + 3 iv,
  // when the caller has them (a cube's own faces); null for sub-squares.
  auto square = [&](auto&& self, const Point& origin, uint32_t s, int u, int v,
                    uint32_t centre, bool flip, uint8_t level, const int64_t* face) -> void {
    const uint32_t h = s / 2;
    if (face != nullptr) {
      if (face[4] < 0) {
        unsigned mask = 0;
        int64_t index[8];
        for (int pos = 0; pos < 8; ++pos) {
          index[pos] = face[kSquareBoundary[pos][0] + 3 * kSquareBoundary[pos][1]];
          if (pos % 2 == 1 && index[pos] >= 0) mask |= 1u << (pos / 2);
        }
        for (const auto& tri : SquareDelaunay(mask)) {
          const uint32_t a = static_cast<uint32_t>(index[tri[0]]);
          uint32_t b = static_cast<uint32_t>(index[tri[1]]);
          uint32_t c = static_cast<uint32_t>(index[tri[2]]);
          if (flip) std::swap(b, c);
          out.simplices.insert(out.simplices.end(), {centre, a, b, c});
          out.level.push_back(level);
        }
        return;
      }
      // The face centre is a vertex: split into the neighbour's faces.
      for (int j = 0; j < 4; ++j) {
        Point sub = origin;
        sub[u] += (j & 1) * h;
        sub[v] += ((j >> 1) & 1) * h;
        self(self, sub, h, u, v, centre, flip, level, nullptr);
      }
      return;
    }
    auto at = [&](int pos) {
      Point p = origin;
      p[u] += kSquareBoundary[pos][0] * h;
      p[v] += kSquareBoundary[pos][1] * h;
      return p;
    };
    Point mid = origin;
    mid[u] += h;
    mid[v] += h;
    // Cube corners are even on this grid, so only an even half side can
    // put the face centre (or a midpoint) on a vertex of C.
    if (h % 2 == 0 && cache.Contains(PackPoint(d, mid))) {
      for (int j = 0; j < 4; ++j) {
        Point sub = origin;
        sub[u] += (j & 1) * h;
        sub[v] += ((j >> 1) & 1) * h;
        self(self, sub, h, u, v, centre, flip, level, nullptr);
      }
      return;
    }
    unsigned mask = 0;
    int64_t index[8];
    for (int pos = 0; pos < 8; ++pos) {
      // Cube corners are even, so an odd half side puts no midpoint on one.
      index[pos] = pos % 2 == 1 && h % 2 == 1 ? -1 : cache.Find(PackPoint(d, at(pos)));
      if (pos % 2 == 1 && index[pos] >= 0) mask |= 1u << (pos / 2);
    }
    for (const auto& tri : SquareDelaunay(mask)) {
      const uint32_t a = static_cast<uint32_t>(index[tri[0]]);
      uint32_t b = static_cast<uint32_t>(index[tri[1]]);
      uint32_t c = static_cast<uint32_t>(index[tri[2]]);
      if (flip) std::swap(b, c);
      out.simplices.insert(out.simplices.end(), {centre, a, b, c});
      out.level.push_back(level);
    }
  };

  // The cube's corners, edge midpoints and face centres are looked up in
  // the hash index, which misses the cache on large meshes: they are
  // prefetched kAhead cubes ahead so that the misses overlap.
  constexpr size_t kAhead = 4;
  auto prefetch = [&](size_t i) {
    const Cube& cube = mesh.cubes[i];
    const uint32_t h = (uint32_t{1} << (grid - cube.level)) / 2;
    const Point low = CubeCorner(d, grid, cube, 0);
    const uint32_t step = h % 2 == 0 ? 1 : 2;  // odd h: corners only
    for (uint32_t z = 0; z < 3; z += step) {
      for (uint32_t y = 0; y < 3; y += step) {
        for (uint32_t x = 0; x < 3; x += step) {
          if (x == 1 && y == 1 && z == 1) continue;  // the cube's own centre
          cache.Prefetch(PackPoint(d, Point{low[0] + x * h, low[1] + y * h, low[2] + z * h}));
        }
      }
    }
  };
  for (size_t i = 0; i < std::min(n, kAhead); ++i) prefetch(i);
  std::vector<uint64_t> centre_keys;
  centre_keys.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    if (i + kAhead < n) prefetch(i + kAhead);
    const Cube& cube = mesh.cubes[i];
    const uint32_t side = uint32_t{1} << (grid - cube.level);
    const Point low = CubeCorner(d, grid, cube, 0);
    Point c = low;
    for (int k = 0; k < d; ++k) c[k] += side / 2;
    const uint32_t centre = base + static_cast<uint32_t>(i);
    centre_keys.push_back(PackPoint(d, c));
    const uint8_t level = static_cast<uint8_t>(cube.level);
    // The indices of the cube's 3 x 3 x 3 points ((x, y, z) at x + 3y + 9z),
    // looked up once: each corner is on three faces, each midpoint on two.
    const uint32_t h = side / 2;
    int64_t lattice[27];
    for (int z = 0; z < 3; ++z) {
      for (int y = 0; y < 3; ++y) {
        for (int x = 0; x < 3; ++x) {
          const bool corner = x != 1 && y != 1 && z != 1;
          const Point p{low[0] + x * h, low[1] + y * h, low[2] + z * h};
          // Cube corners are even, so an odd h puts only corners on one.
          lattice[x + 3 * y + 9 * z] =
              (x == 1 && y == 1 && z == 1) || (h % 2 == 1 && !corner)
                  ? -1
                  : cache.Find(PackPoint(d, p));
        }
      }
    }
    for (int a = 0; a < d; ++a) {
      const int u = a == 0 ? 1 : 0;
      const int v = a == 2 ? 1 : 2;
      // A counter-clockwise (u, v) triangle has normal +e_a for a = 0, 2
      // and -e_a for a = 1; the cone is positive when it points outward.
      const int sigma = a == 1 ? -1 : 1;
      for (int upper = 0; upper < 2; ++upper) {
        Point origin = low;
        origin[a] += upper * side;
        const int outward = upper ? 1 : -1;
        int64_t face[9];
        for (int iv = 0; iv < 3; ++iv) {
          for (int iu = 0; iu < 3; ++iu) {
            int at[3];
            at[a] = 2 * upper;
            at[u] = iu;
            at[v] = iv;
            face[iu + 3 * iv] = lattice[at[0] + 3 * at[1] + 9 * at[2]];
          }
        }
        square(square, origin, side, u, v, centre, sigma * outward < 0, level, face);
      }
    }
  }

  out.coords.resize((size_t{base} + n) * d);
  auto unpack = [&](size_t v, uint64_t key) {
    const Point pt = UnpackPoint(d, key);
    for (int k = 0; k < d; ++k) out.coords[v * d + k] = pt[k];
  };
  for (size_t v = 0; v < base; ++v) unpack(v, cache.keys()[v]);
  for (size_t v = 0; v < n; ++v) unpack(base + v, centre_keys[v]);
  return out;
}

}  // namespace diamesh
