#include "core/validate/validate.h"

#include <algorithm>
#include <map>
#include <set>
#include <numeric>
#include <vector>

#include "absl/container/flat_hash_set.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/bisection/cube_template.h"
#include "core/cubes/vertex_cache.h"
#include "core/grid/exact_det.h"
#include "core/util/radix_sort.h"
#include "core/util/sort_prefix.h"

namespace diamesh {
namespace {

using Facet = std::array<uint32_t, kMaxDim>;

std::string FacetToString(const SimplexMesh& mesh, const Facet& f) {
  std::vector<std::string> parts;
  for (int v = 0; v < mesh.dim; ++v) {
    const Point p = mesh.vertex(f[v]);
    std::vector<uint32_t> c(p.begin(), p.begin() + mesh.dim);
    parts.push_back(absl::StrCat("(", absl::StrJoin(c, " "), ")"));
  }
  return absl::StrJoin(parts, " ");
}

bool OnDomainBoundary(const SimplexMesh& mesh, const Facet& f) {
  const uint32_t top = uint32_t{1} << mesh.grid;
  for (int k = 0; k < mesh.dim; ++k) {
    for (uint32_t wall : {uint32_t{0}, top}) {
      bool all = true;
      for (int v = 0; v < mesh.dim && all; ++v) {
        all = mesh.coords[size_t{f[v]} * mesh.dim + k] == wall;
      }
      if (all) return true;
    }
  }
  return false;
}

}  // namespace

__int128 SignedScaledVolume(const SimplexMesh& mesh, size_t t) {
  const int d = mesh.dim;
  const uint32_t* s = mesh.simplex(t);
  GridMatrix a{};
  for (int r = 0; r < d; ++r) {
    for (int c = 0; c < d; ++c) {
      a[r][c] = int64_t{mesh.coords[size_t{s[r + 1]} * d + c]} -
                int64_t{mesh.coords[size_t{s[0]} * d + c]};
    }
  }
  return ExactDet(d, a);
}

unsigned __int128 ScaledVolume(const SimplexMesh& mesh, size_t t) {
  const __int128 det = SignedScaledVolume(mesh, t);
  return static_cast<unsigned __int128>(det < 0 ? -det : det);
}

absl::Status CheckOrientation(const SimplexMesh& mesh) {
  const size_t nv = mesh.num_vertices();
  size_t negative = 0, degenerate = 0, first = 0;
  for (size_t t = 0; t < mesh.num_simplices(); ++t) {
    const uint32_t* s = mesh.simplex(t);
    if (std::any_of(s, s + mesh.dim + 1, [nv](uint32_t v) { return v >= nv; })) {
      return absl::FailedPreconditionError(
          absl::StrCat("simplex ", t, " has a vertex index out of range"));
    }
    const __int128 det = SignedScaledVolume(mesh, t);
    if (det > 0) continue;
    if (negative + degenerate == 0) first = t;
    (det < 0 ? negative : degenerate) += 1;
  }
  if (negative + degenerate == 0) return absl::OkStatus();
  std::vector<std::string> pts;
  for (int v = 0; v <= mesh.dim; ++v) {
    const Point p = mesh.vertex(mesh.simplex(first)[v]);
    pts.push_back(absl::StrCat("(", absl::StrJoin(p.begin(), p.begin() + mesh.dim, " "), ")"));
  }
  return absl::FailedPreconditionError(absl::StrCat(
      negative, " of ", mesh.num_simplices(), " simplices are negatively oriented and ",
      degenerate, " degenerate; the first is simplex ", first, ": ", absl::StrJoin(pts, " ")));
}

absl::Status CheckConforming(const SimplexMesh& mesh) {
  const int d = mesh.dim;
  const size_t nv = mesh.num_vertices();
  const size_t ns = mesh.num_simplices();
  if (mesh.simplices.size() != ns * (d + 1)) {
    return absl::FailedPreconditionError("simplex array is not a multiple of d+1");
  }
  for (size_t i = 0; i < mesh.simplices.size(); ++i) {
    if (mesh.simplices[i] >= nv) {
      return absl::FailedPreconditionError(absl::StrCat(
          "simplex ", i / (d + 1), " has vertex index ", mesh.simplices[i],
          " but there are ", nv, " vertices"));
    }
  }
  std::vector<Facet> facets;
  facets.reserve(ns * (d + 1));
  for (size_t t = 0; t < ns; ++t) {
    if (ScaledVolume(mesh, t) == 0) {
      return absl::FailedPreconditionError(
          absl::StrCat("simplex ", t, " is degenerate (zero volume)"));
    }
    const uint32_t* s = mesh.simplex(t);
    for (int skip = 0; skip <= d; ++skip) {
      Facet f{};
      int n = 0;
      for (int v = 0; v <= d; ++v) {
        if (v != skip) f[n++] = s[v];
      }
      SortPrefix(f, d);
      facets.push_back(f);
    }
  }
  std::sort(facets.begin(), facets.end());
  for (size_t i = 0; i < facets.size();) {
    size_t j = i;
    while (j < facets.size() && facets[j] == facets[i]) ++j;
    const size_t count = j - i;
    if (count > 2) {
      return absl::FailedPreconditionError(absl::StrCat(
          "facet ", FacetToString(mesh, facets[i]), " is shared by ", count,
          " simplices"));
    }
    if (count == 1 && !OnDomainBoundary(mesh, facets[i])) {
      return absl::FailedPreconditionError(absl::StrCat(
          "interior facet ", FacetToString(mesh, facets[i]),
          " belongs to one simplex only: the mesh has a crack or a hanging "
          "vertex there"));
    }
    if (count == 2 && OnDomainBoundary(mesh, facets[i])) {
      return absl::FailedPreconditionError(absl::StrCat(
          "boundary facet ", FacetToString(mesh, facets[i]),
          " is shared by two simplices"));
    }
    i = j;
  }
  return absl::OkStatus();
}

absl::Status CheckVolume(const SimplexMesh& mesh) {
  __int128 sum = 0;
  for (size_t t = 0; t < mesh.num_simplices(); ++t) sum += SignedScaledVolume(mesh, t);
  const __int128 expect = static_cast<__int128>(Factorial(mesh.dim)) << (mesh.dim * mesh.grid);
  if (sum != expect) {
    auto frac = [](__int128 v) { return static_cast<double>(v); };
    return absl::FailedPreconditionError(absl::StrCat(
        "the simplices' volumes sum to ", frac(sum) / frac(expect),
        " of the domain, not exactly 1"));
  }
  return absl::OkStatus();
}

int CountShapeClasses(const SimplexMesh& mesh) {
  const int d = mesh.dim;
  std::set<std::vector<uint64_t>> classes;
  std::vector<uint64_t> sq((d + 1) * (d + 1));
  const size_t nv = mesh.num_vertices();
  for (size_t t = 0; t < mesh.num_simplices(); ++t) {
    const uint32_t* s = mesh.simplex(t);
    if (std::any_of(s, s + d + 1, [nv](uint32_t v) { return v >= nv; })) continue;
    uint64_t g = 0;
    for (int a = 0; a <= d; ++a) {
      for (int b = 0; b <= d; ++b) {
        uint64_t l = 0;
        for (int k = 0; k < d; ++k) {
          const int64_t diff = int64_t{mesh.coords[size_t{s[a]} * d + k]} -
                               int64_t{mesh.coords[size_t{s[b]} * d + k]};
          l += static_cast<uint64_t>(diff * diff);
        }
        sq[a * (d + 1) + b] = l;
        g = std::gcd(g, l);
      }
    }
    // All vertices coincide (all lengths 0): the all-zero signature.
    if (g == 0) g = 1;
    std::vector<std::vector<uint64_t>> rows(d + 1);
    for (int a = 0; a <= d; ++a) {
      for (int b = 0; b <= d; ++b) rows[a].push_back(sq[a * (d + 1) + b] / g);
      std::sort(rows[a].begin(), rows[a].end());
    }
    std::sort(rows.begin(), rows.end());
    std::vector<uint64_t> sig;
    for (const auto& r : rows) sig.insert(sig.end(), r.begin(), r.end());
    classes.insert(std::move(sig));
  }
  return static_cast<int>(classes.size());
}

int64_t MaxValence(const SimplexMesh& mesh) {
  std::vector<int64_t> count(mesh.num_vertices(), 0);
  for (uint32_t v : mesh.simplices) {
    if (v < count.size()) ++count[v];  // bad indices are CheckConforming's to report
  }
  int64_t m = 0;
  for (int64_t c : count) m = std::max(m, c);
  return m;
}

int64_t CountDiamonds(const SimplexMesh& mesh) {
  const int d = mesh.dim;
  // Distinct spine midpoints by a radix sort: at 2x10^7 simplices a hash
  // set took 1.7 s, as long as the triangulation.
  std::vector<uint64_t> centres;
  centres.reserve(std::min(mesh.num_simplices(), mesh.diamond_class.size()));
  const size_t nv = mesh.num_vertices();
  for (size_t t = 0; t < mesh.num_simplices() && t < mesh.diamond_class.size(); ++t) {
    const uint32_t* s = mesh.simplex(t);
    if (mesh.diamond_class[t] >= d) continue;
    const int end = d - mesh.diamond_class[t];
    if (s[0] >= nv || s[end] >= nv) continue;
    Point mid{};
    for (int k = 0; k < d; ++k) {
      mid[k] = static_cast<uint32_t>((uint64_t{mesh.coords[size_t{s[0]} * d + k]} + mesh.coords[size_t{s[end]} * d + k]) / 2);
    }
    centres.push_back(PackPoint(d, mid));
  }
  if (centres.size() >= (size_t{1} << 32)) {
    std::sort(centres.begin(), centres.end());
    return std::unique(centres.begin(), centres.end()) - centres.begin();
  }
  return static_cast<int64_t>(CountDistinctKeys(std::move(centres), d * PointKeyBits(d)));
}

absl::Status CheckTheorem51(const SimplexMesh& mesh, size_t num_cubes) {
  const int64_t lo = static_cast<int64_t>(num_cubes) * Factorial(mesh.dim);
  const int64_t hi = lo << mesh.dim;
  const int64_t n = static_cast<int64_t>(mesh.num_simplices());
  if (n < lo || n > hi) {
    return absl::FailedPreconditionError(absl::StrCat(
        n, " simplices is outside Theorem 5.1's bounds [", lo, ", ", hi,
        "] for ", num_cubes, " cubes"));
  }
  return absl::OkStatus();
}

int64_t ClosedFormSimplexCount(const CubeMesh& mesh,
                               bool refine_every_cube_centre) {
  const int d = mesh.dim;
  const int grid = MaxLevelOf(mesh) + 1;
  const VertexCache cache = VertexCache::Build(mesh, grid);
  int64_t total = 0;
  // Faces of a cube are rho in {-1,0,1}^d with a nonzero set of free axes;
  // an edge is a face with exactly one free axis.
  int n = 1;
  for (int k = 0; k < d; ++k) n *= 3;
  for (const Cube& cube : mesh.cubes) {
    const int64_t h = int64_t{1} << (grid - cube.level - 1);
    std::vector<std::array<int, kMaxDim>> refined_edges;
    for (int idx = 0; idx < n; ++idx) {
      std::array<int, kMaxDim> rho{};
      int free = 0, rest = idx;
      Point p{};
      for (int k = 0; k < d; ++k) {
        rho[k] = rest % 3 - 1;
        rest /= 3;
        free += rho[k] == 0;
        p[k] = static_cast<uint32_t>((2 * int64_t{cube.pos[k]} + 1) * h + rho[k] * h);
      }
      if (free == 1 && cache.Contains(PackPoint(d, p))) refined_edges.push_back(rho);
    }
    total += Factorial(d);
    if (refined_edges.empty()) {
      if (refine_every_cube_centre) total += Factorial(d);
      continue;
    }
    for (int idx = 0; idx < n; ++idx) {
      std::array<int, kMaxDim> rho{};
      int k_dim = 0, rest = idx;
      for (int k = 0; k < d; ++k) {
        rho[k] = rest % 3 - 1;
        rest /= 3;
        k_dim += rho[k] == 0;
      }
      if (k_dim == 0) continue;
      bool contains = false;
      for (const auto& e : refined_edges) {
        bool ok = true;
        for (int k = 0; k < d && ok; ++k) {
          // The edge lies in the face iff they agree where the face is fixed
          // and the edge's free axis is free in the face.
          if (rho[k] != 0 && rho[k] != e[k]) ok = false;
          if (e[k] == 0 && rho[k] != 0) ok = false;
        }
        if (ok) { contains = true; break; }
      }
      if (contains) total += Factorial(d - k_dim) * Factorial(k_dim);
    }
  }
  return total;
}

absl::Status CheckTriangulation(const SimplexMesh& mesh, size_t num_cubes) {
  if (absl::Status st = CheckConforming(mesh); !st.ok()) return st;
  if (absl::Status st = CheckOrientation(mesh); !st.ok()) return st;
  if (absl::Status st = CheckVolume(mesh); !st.ok()) return st;
  const int classes = CountShapeClasses(mesh);
  if (classes > mesh.dim) {
    return absl::FailedPreconditionError(absl::StrCat(
        "the simplices fall into ", classes, " similarity classes, more than d = ",
        mesh.dim));
  }
  const int64_t bound = Factorial(mesh.dim) << mesh.dim;
  if (int64_t v = MaxValence(mesh); v > bound) {
    return absl::FailedPreconditionError(absl::StrCat(
        "a vertex has ", v, " incident simplices, above the bound 2^d d! = ", bound));
  }
  if (num_cubes > 0) return CheckTheorem51(mesh, num_cubes);
  return absl::OkStatus();
}

}  // namespace diamesh
