#include "core/surface/isosurface.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numeric>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"
#include "core/cubes/vertex_cache.h"
#include "core/field/field_interpolation.h"

namespace diamesh {
namespace {

// The sign of the orientation determinant of simplex t (exact).
int OrientationSign(const SimplexMesh& mesh, const uint32_t* s) {
  const int d = mesh.dim;
  __int128 m[3][3];
  for (int r = 0; r < d; ++r) {
    for (int c = 0; c < d; ++c) {
      m[r][c] = static_cast<__int128>(mesh.coords[size_t{s[r + 1]} * d + c]) -
                static_cast<__int128>(mesh.coords[size_t{s[0]} * d + c]);
    }
  }
  __int128 det;
  if (d == 2) {
    det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
  } else {
    // Entries are below 2^21 in 3D, so each product stays below 2^63 and
    // the cofactor expansion below 2^127.
    det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
          m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
          m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  }
  return det > 0 ? 1 : (det < 0 ? -1 : 0);
}

bool IsEvenPermutation(const std::array<int, 4>& p) {
  int inversions = 0;
  for (int i = 0; i < 4; ++i) {
    for (int j = i + 1; j < 4; ++j) inversions += p[i] > p[j];
  }
  return inversions % 2 == 0;
}

// For a lone vertex k of a tetrahedron: the other three (p, q, r) with
// (k, p, q, r) an even permutation of (0, 1, 2, 3).
constexpr int kLone3[4][3] = {{1, 2, 3}, {0, 3, 2}, {3, 0, 1}, {2, 1, 0}};
// For a lone vertex k of a triangle: (p, q) with (k, p, q) a rotation.
constexpr int kLone2[3][2] = {{1, 2}, {2, 0}, {0, 1}};

class Extractor {
 public:
  Extractor(const SimplexMesh& mesh, const std::vector<float>& values, double iso)
      : mesh_(mesh), values_(values), iso_(iso),
        scale_(std::ldexp(1.0, -mesh.grid)) {
    out_.dim = mesh.dim;
  }

  TriangleMesh Run() {
    const int d = mesh_.dim;
    const size_t ns = mesh_.num_simplices();
    for (size_t t = 0; t < ns; ++t) {
      const uint32_t* s = mesh_.simplex(t);
      unsigned above = 0;
      for (int v = 0; v <= d; ++v) {
        if (double{values_[s[v]]} >= iso_) above |= 1u << v;
      }
      const unsigned full = (1u << (d + 1)) - 1;
      if (above == 0 || above == full) continue;
      const bool negative = OrientationSign(mesh_, s) < 0;
      if (d == 2) {
        Triangle2(s, above, negative);
      } else {
        Tetrahedron(s, above, negative);
      }
    }
    return std::move(out_);
  }

 private:
  bool Above(const uint32_t* s, int v) const {
    return double{values_[s[v]]} >= iso_;
  }

  // The surface vertex on the mesh edge (s[i], s[j]), one endpoint below.
  uint32_t Crossing(const uint32_t* s, int i, int j) {
    uint32_t lo = s[i], hi = s[j];
    if (lo > hi) std::swap(lo, hi);
    const uint64_t key = (uint64_t{lo} << 32) | hi;
    auto [it, inserted] = index_.try_emplace(
        key, static_cast<uint32_t>(out_.points.size() / 3));
    if (inserted) {
      uint32_t below = lo, above = hi;
      if (double{values_[below]} >= iso_) std::swap(below, above);
      const double fb = values_[below], fa = values_[above];
      const double t = (iso_ - fb) / (fa - fb);  // in (0, 1]: fb < iso <= fa
      const int d = mesh_.dim;
      for (int k = 0; k < 3; ++k) {
        if (k >= d) {
          out_.points.push_back(0.0);
          continue;
        }
        const double pb = mesh_.coords[size_t{below} * d + k] * scale_;
        const double pa = mesh_.coords[size_t{above} * d + k] * scale_;
        // Exact when pa == pb, so points on a boundary face stay on it.
        out_.points.push_back(t >= 1.0 ? pa : pb + t * (pa - pb));
      }
    }
    return it->second;
  }

  double Dist2(uint32_t a, uint32_t b) const {
    double s = 0;
    for (int k = 0; k < 3; ++k) {
      const double x = out_.points[size_t{a} * 3 + k] - out_.points[size_t{b} * 3 + k];
      s += x * x;
    }
    return s;
  }

  void Emit(uint32_t a, uint32_t b, uint32_t c, bool flip) {
    if (flip) std::swap(b, c);
    out_.triangles.insert(out_.triangles.end(), {a, b, c});
  }

  void Triangle2(const uint32_t* s, unsigned above, bool negative) {
    const int count = std::popcount(above);
    const bool lone_above = count == 1;
    int k = 0;
    while (((above >> k) & 1u) != (lone_above ? 1u : 0u)) ++k;
    const int p = kLone2[k][0], q = kLone2[k][1];
    uint32_t a = Crossing(s, k, p), b = Crossing(s, k, q);
    // A lone vertex below with positive orientation gives the right-hand
    // normal towards above.
    if (lone_above != negative) std::swap(a, b);
    out_.triangles.insert(out_.triangles.end(), {a, b});
  }

  void Tetrahedron(const uint32_t* s, unsigned above, bool negative) {
    const int count = std::popcount(above);
    if (count == 1 || count == 3) {
      const bool lone_above = count == 1;
      int k = 0;
      while (((above >> k) & 1u) != (lone_above ? 1u : 0u)) ++k;
      const int* o = kLone3[k];
      const uint32_t a = Crossing(s, k, o[0]);
      const uint32_t b = Crossing(s, k, o[1]);
      const uint32_t c = Crossing(s, k, o[2]);
      // (e_kp, e_kq, e_kr) has its normal away from k for a positive
      // tetrahedron, i.e. towards above when k is below.
      Emit(a, b, c, lone_above != negative);
      return;
    }
    // Two below (a, b), two above (c, d), with (a, b, c, d) even.
    std::array<int, 4> perm{};
    int nb = 0, na = 2;
    for (int v = 0; v < 4; ++v) {
      if ((above >> v) & 1u) {
        perm[na++] = v;
      } else {
        perm[nb++] = v;
      }
    }
    if (!IsEvenPermutation(perm)) std::swap(perm[2], perm[3]);
    const int a = perm[0], b = perm[1], c = perm[2], d = perm[3];
    // The quad e_ac, e_ad, e_bd, e_bc, counter-clockwise seen from above.
    const uint32_t ac = Crossing(s, a, c), ad = Crossing(s, a, d);
    const uint32_t bd = Crossing(s, b, d), bc = Crossing(s, b, c);
    if (Dist2(ac, bd) <= Dist2(ad, bc)) {
      Emit(ac, ad, bd, negative);
      Emit(ac, bd, bc, negative);
    } else {
      Emit(ad, bd, bc, negative);
      Emit(ad, bc, ac, negative);
    }
  }

  const SimplexMesh& mesh_;
  const std::vector<float>& values_;
  const double iso_;
  const double scale_;
  TriangleMesh out_;
  absl::flat_hash_map<uint64_t, uint32_t> index_;
};

void PutU32(std::string& buf, uint32_t v) {
  for (int b = 0; b < 4; ++b) buf.push_back(static_cast<char>((v >> (8 * b)) & 0xffu));
}

void PutF32(std::string& buf, double x) {
  const float f = static_cast<float>(x);
  uint32_t bits;
  std::memcpy(&bits, &f, sizeof bits);
  PutU32(buf, bits);
}

std::string FormatPoint(const TriangleMesh& mesh, uint32_t v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.9g %.9g %.9g)", mesh.points[size_t{v} * 3],
                mesh.points[size_t{v} * 3 + 1], mesh.points[size_t{v} * 3 + 2]);
  return buf;
}

}  // namespace

absl::StatusOr<TriangleMesh> ExtractIsosurface(
    const SimplexMesh& mesh, const std::vector<float>& vertex_values, double iso) {
  if (mesh.dim != 2 && mesh.dim != 3) {
    return absl::InvalidArgumentError(absl::StrCat(
        "marching simplices supports d = 2 (segments) and d = 3 (triangles), "
        "not d = ", mesh.dim));
  }
  if (mesh.coords.size() % mesh.dim != 0 ||
      mesh.simplices.size() % (mesh.dim + 1) != 0) {
    return absl::InvalidArgumentError("malformed simplex mesh arrays");
  }
  const size_t nv = mesh.num_vertices();
  if (vertex_values.size() != nv) {
    return absl::InvalidArgumentError(absl::StrCat(
        "got ", vertex_values.size(), " vertex values for ", nv, " vertices"));
  }
  if (!std::isfinite(iso)) {
    return absl::InvalidArgumentError(absl::StrCat("the iso value ", iso, " is not finite"));
  }
  for (size_t v = 0; v < nv; ++v) {
    if (!std::isfinite(vertex_values[v])) {
      return absl::InvalidArgumentError(absl::StrCat(
          "the value of vertex ", v, " is not finite: ", vertex_values[v]));
    }
  }
  for (uint32_t v : mesh.simplices) {
    if (v >= nv) {
      return absl::InvalidArgumentError(absl::StrCat(
          "a simplex has vertex index ", v, " but there are ", nv, " vertices"));
    }
  }
  return Extractor(mesh, vertex_values, iso).Run();
}

absl::StatusOr<TriangleMesh> ExtractIsosurfaceFromCubes(
    const CubeMesh& cubes, const std::function<double(const double*)>& f,
    double iso) {
  if (cubes.dim != 2 && cubes.dim != 3) {
    return absl::InvalidArgumentError(absl::StrCat(
        "cell-by-cell extraction supports d = 2 and d = 3, not d = ", cubes.dim));
  }
  if (absl::Status st = ValidateCubeMesh(cubes); !st.ok()) return st;
  const int d = cubes.dim;
  const int grid = MaxLevelOf(cubes);
  // Vertices are the cube corners, deduplicated by position: an index pair
  // is then a geometric edge.
  const VertexCache cache = VertexCache::Build(cubes, grid);
  SimplexMesh sm;
  sm.dim = d;
  sm.grid = grid;
  sm.coords.resize(cache.size() * d);
  for (size_t v = 0; v < cache.size(); ++v) {
    const Point p = UnpackPoint(d, cache.keys()[v]);
    for (int k = 0; k < d; ++k) sm.coords[v * d + k] = p[k];
  }
  const int64_t kuhn = Factorial(d);
  sm.simplices.reserve(cubes.cubes.size() * kuhn * (d + 1));
  std::array<uint32_t, 8> corner{};
  for (const Cube& c : cubes.cubes) {
    for (unsigned j = 0; j < (1u << d); ++j) {
      corner[j] = static_cast<uint32_t>(cache.Find(PackPoint(d, CubeCorner(d, grid, c, j))));
    }
    std::array<int, 3> axes{0, 1, 2};
    do {
      unsigned j = 0;
      sm.simplices.push_back(corner[j]);
      for (int k = 0; k < d; ++k) {
        j |= 1u << axes[k];
        sm.simplices.push_back(corner[j]);
      }
    } while (std::next_permutation(axes.begin(), axes.begin() + d));
  }
  return ExtractIsosurface(sm, SampleAtVertices(sm, f), iso);
}

absl::Status WritePly(const TriangleMesh& mesh, std::ostream& out, PlyFormat format) {
  const bool segments = mesh.dim == 2;
  const size_t nv = mesh.num_points(), nc = mesh.num_cells();
  out << "ply\nformat "
      << (format == PlyFormat::kAscii ? "ascii" : "binary_little_endian")
      << " 1.0\ncomment diamesh isosurface\n"
      << "element vertex " << nv << "\n"
      << "property float x\nproperty float y\nproperty float z\n";
  if (segments) {
    out << "element edge " << nc << "\nproperty int vertex1\nproperty int vertex2\n";
  } else {
    out << "element face " << nc << "\nproperty list uchar int vertex_indices\n";
  }
  out << "end_header\n";
  const int per = segments ? 2 : 3;
  if (format == PlyFormat::kAscii) {
    char buf[96];
    for (size_t v = 0; v < nv; ++v) {
      std::snprintf(buf, sizeof buf, "%.9g %.9g %.9g\n", mesh.points[v * 3],
                    mesh.points[v * 3 + 1], mesh.points[v * 3 + 2]);
      out << buf;
    }
    for (size_t c = 0; c < nc; ++c) {
      if (!segments) out << "3 ";
      for (int i = 0; i < per; ++i) {
        out << mesh.triangles[c * per + i] << (i + 1 < per ? " " : "\n");
      }
    }
  } else {
    std::string buf;
    constexpr size_t kChunk = 1 << 16;
    buf.reserve(kChunk + 64);
    auto flush = [&](bool force) {
      if (force || buf.size() >= kChunk) {
        out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
        buf.clear();
      }
    };
    for (size_t v = 0; v < nv; ++v) {
      for (int k = 0; k < 3; ++k) PutF32(buf, mesh.points[v * 3 + k]);
      flush(false);
    }
    for (size_t c = 0; c < nc; ++c) {
      if (!segments) buf.push_back(static_cast<char>(3));
      for (int i = 0; i < per; ++i) PutU32(buf, mesh.triangles[c * per + i]);
      flush(false);
    }
    flush(true);
  }
  if (!out) return absl::DataLossError("writing the PLY output failed");
  return absl::OkStatus();
}

absl::Status WriteObj(const TriangleMesh& mesh, std::ostream& out) {
  const bool segments = mesh.dim == 2;
  const int per = segments ? 2 : 3;
  out << "# diamesh isosurface: " << mesh.num_points() << " vertices, "
      << mesh.num_cells() << (segments ? " segments\n" : " triangles\n");
  char buf[96];
  for (size_t v = 0; v < mesh.num_points(); ++v) {
    std::snprintf(buf, sizeof buf, "v %.9g %.9g %.9g\n", mesh.points[v * 3],
                  mesh.points[v * 3 + 1], mesh.points[v * 3 + 2]);
    out << buf;
  }
  for (size_t c = 0; c < mesh.num_cells(); ++c) {
    out << (segments ? "l" : "f");
    for (int i = 0; i < per; ++i) out << ' ' << (mesh.triangles[c * per + i] + 1);
    out << '\n';
  }
  if (!out) return absl::DataLossError("writing the OBJ output failed");
  return absl::OkStatus();
}

namespace {

struct FacetInfo {
  int count = 0;
  int orientation = 0;  // sum of +1 / -1 traversal directions
};

// Runs over the facets of every cell, calling visit(cell, key, a, b, dir)
// with the facet's points a (and b for triangles; b == a for segments).
template <typename Visit>
bool ForEachFacet(const TriangleMesh& mesh, Visit&& visit) {
  const int per = mesh.dim == 2 ? 2 : 3;
  const size_t nv = mesh.num_points();
  for (size_t c = 0; c < mesh.num_cells(); ++c) {
    const uint32_t* t = &mesh.triangles[c * per];
    bool bad = false;
    for (int i = 0; i < per; ++i) {
      bad |= t[i] >= nv;
      for (int j = 0; j < i; ++j) bad |= t[i] == t[j];
    }
    if (bad) {
      if (!visit(c, uint64_t{0}, 0u, 0u, 0, true)) return false;
      continue;
    }
    if (per == 2) {
      if (!visit(c, uint64_t{t[0]}, t[0], t[0], 1, false)) return false;
      if (!visit(c, uint64_t{t[1]}, t[1], t[1], -1, false)) return false;
    } else {
      for (int i = 0; i < 3; ++i) {
        const uint32_t a = t[i], b = t[(i + 1) % 3];
        const uint64_t key = (uint64_t{std::min(a, b)} << 32) | std::max(a, b);
        if (!visit(c, key, a, b, a < b ? 1 : -1, false)) return false;
      }
    }
  }
  return true;
}

bool OnBoundary(const TriangleMesh& mesh, uint32_t a, uint32_t b, double lo, double hi) {
  const int dims = mesh.dim == 2 ? 2 : 3;
  for (int k = 0; k < dims; ++k) {
    const double x = mesh.points[size_t{a} * 3 + k], y = mesh.points[size_t{b} * 3 + k];
    if ((x == lo && y == lo) || (x == hi && y == hi)) return true;
  }
  return false;
}

absl::flat_hash_map<uint64_t, FacetInfo> CollectFacets(const TriangleMesh& mesh) {
  absl::flat_hash_map<uint64_t, FacetInfo> facets;
  facets.reserve(mesh.num_cells() * 2);
  ForEachFacet(mesh, [&](size_t, uint64_t key, uint32_t, uint32_t, int dir, bool bad) {
    if (!bad) {
      FacetInfo& f = facets[key];
      ++f.count;
      f.orientation += dir;
    }
    return true;
  });
  return facets;
}

}  // namespace

WatertightCensus CountWatertight(const TriangleMesh& mesh, double domain_lo,
                                 double domain_hi) {
  WatertightCensus census;
  const absl::flat_hash_map<uint64_t, FacetInfo> facets = CollectFacets(mesh);
  census.facets = static_cast<int64_t>(facets.size());
  ForEachFacet(mesh, [&](size_t, uint64_t, uint32_t, uint32_t, int, bool bad) {
    census.degenerate_cells += bad;
    return true;
  });
  // One representative point pair per facet: walk the cells again, counting
  // each facet the first time it is met.
  absl::flat_hash_map<uint64_t, bool> seen;
  seen.reserve(facets.size());
  ForEachFacet(mesh, [&](size_t, uint64_t key, uint32_t a, uint32_t b, int, bool bad) {
    if (bad || !seen.try_emplace(key, true).second) return true;
    const FacetInfo& f = facets.at(key);
    const bool boundary = OnBoundary(mesh, a, b, domain_lo, domain_hi);
    if (f.count >= 3) {
      ++census.non_manifold;
    } else if (f.count == 1) {
      ++(boundary ? census.boundary_single : census.open_interior);
    } else if (f.orientation != 0) {
      ++census.misoriented;
    }
    return true;
  });
  return census;
}

absl::Status CheckWatertight(const TriangleMesh& mesh, double domain_lo,
                             double domain_hi) {
  if (mesh.dim != 2 && mesh.dim != 3) {
    return absl::InvalidArgumentError(absl::StrCat("surface dimension ", mesh.dim));
  }
  const int per = mesh.dim;
  if (mesh.points.size() % 3 != 0 || mesh.triangles.size() % per != 0) {
    return absl::FailedPreconditionError("malformed surface arrays");
  }
  const absl::flat_hash_map<uint64_t, FacetInfo> facets = CollectFacets(mesh);
  const char* what = mesh.dim == 2 ? "vertex" : "edge";
  const char* cells = mesh.dim == 2 ? "segments" : "triangles";
  absl::Status status = absl::OkStatus();
  ForEachFacet(mesh, [&](size_t c, uint64_t key, uint32_t a, uint32_t b, int, bool bad) {
    if (bad) {
      status = absl::FailedPreconditionError(absl::StrCat(
          "cell ", c, " has a repeated or out-of-range vertex index"));
      return false;
    }
    const FacetInfo& f = facets.at(key);
    const std::string name =
        mesh.dim == 2 ? absl::StrCat(what, " ", a, " ", FormatPoint(mesh, a))
                      : absl::StrCat(what, " ", a, "-", b, " ", FormatPoint(mesh, a),
                                     " ", FormatPoint(mesh, b));
    if (f.count >= 3) {
      status = absl::FailedPreconditionError(
          absl::StrCat(name, " is shared by ", f.count, " ", cells));
      return false;
    }
    if (f.count == 1 && !OnBoundary(mesh, a, b, domain_lo, domain_hi)) {
      status = absl::FailedPreconditionError(absl::StrCat(
          "interior ", name, " belongs to one of the ", cells,
          " only: the surface has a crack there"));
      return false;
    }
    return true;
  });
  return status;
}

}  // namespace diamesh
