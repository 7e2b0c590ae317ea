#include "core/surface/axis_slice.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cstdlib>
#include <utility>

#include "absl/container/flat_hash_map.h"
#include "absl/container/flat_hash_set.h"
#include "absl/strings/str_cat.h"

namespace diamesh {
namespace {

using i128 = __int128;

// The point x / w (w > 0), in the current axes.
struct ExactPoint {
  std::array<i128, kMaxDim> x{};
  i128 w = 1;
};

// A mesh between two cuts.
struct Stage {
  int dim = 0;
  std::vector<int> axes;  // the original axis of each coordinate
  std::vector<ExactPoint> points;
  std::vector<uint32_t> cells;
  std::vector<uint8_t> level, diamond_class;
  std::vector<double> values;
};

absl::Status TooLarge() {
  return absl::InvalidArgumentError(
      "the exact cut needs more than 128 bits: give the slice values fewer decimal digits");
}

// a * b - c * d, false on overflow.
bool MulSub(i128 a, i128 b, i128 c, i128 d, i128* out) {
  i128 ab, cd;
  return !__builtin_mul_overflow(a, b, &ab) && !__builtin_mul_overflow(c, d, &cd) &&
         !__builtin_sub_overflow(ab, cd, out);
}

i128 Abs(i128 a) { return a < 0 ? -a : a; }

i128 Gcd(i128 a, i128 b) {
  a = Abs(a);
  b = Abs(b);
  while (b != 0) a = std::exchange(b, a % b);
  return a;
}

// Cuts `in` by coordinate `col` = n / m into `out`.
absl::Status CutOnce(const Stage& in, int col, i128 n, i128 m, Stage& out) {
  const int d = in.dim;
  // h_v = m x_v - n w_v has the sign of x_v / w_v - n / m.
  std::vector<i128> h(in.points.size());
  for (size_t v = 0; v < in.points.size(); ++v) {
    if (!MulSub(in.points[v].x[col], m, n, in.points[v].w, &h[v])) return TooLarge();
  }
  // On the plane counts as below (c + epsilon).
  auto above = [&](uint32_t v) { return h[v] > 0; };

  out = Stage{};
  out.dim = d - 1;
  out.axes = in.axes;
  out.axes.erase(out.axes.begin() + col);
  absl::flat_hash_map<std::pair<uint32_t, uint32_t>, uint32_t> crossing;
  absl::Status error;
  // The point where edge (a below, b above) crosses; a vertex on the plane
  // is its own crossing point.
  auto point_of = [&](uint32_t a, uint32_t b) -> uint32_t {
    if (h[a] == 0) b = a;
    if (h[b] == 0) a = b;
    auto [it, fresh] = crossing.try_emplace({a, b}, static_cast<uint32_t>(out.points.size()));
    if (!fresh) return it->second;
    const ExactPoint& pa = in.points[a];
    const ExactPoint& pb = in.points[b];
    ExactPoint p;
    double value = 0;
    if (a == b) {
      p = pa;
      if (!in.values.empty()) value = in.values[a];
    } else {
      // (h_b a - h_a b) / (h_b - h_a), in numerators over w.
      const i128 ha = h[a], hb = h[b];
      bool ok = MulSub(hb, pa.w, ha, pb.w, &p.w);
      for (int k = 0; k < d && ok; ++k) ok = MulSub(hb, pa.x[k], ha, pb.x[k], &p.x[k]);
      if (!ok) {
        error = TooLarge();
        return 0;
      }
      if (!in.values.empty()) {
        // The weights of a and b in p: h_b w_a and -h_a w_b, over p's w.
        const double wa = double(hb) * double(pa.w), wb = -double(ha) * double(pb.w);
        value = (wa * in.values[a] + wb * in.values[b]) / (wa + wb);
      }
    }
    ExactPoint kept;
    i128 g = p.w;
    for (int k = 0, j = 0; k < d; ++k) {
      if (k == col) continue;
      kept.x[j++] = p.x[k];
      g = Gcd(g, p.x[k]);
    }
    kept.w = p.w;
    if (g > 1) {
      kept.w /= g;
      for (int j = 0; j < d - 1; ++j) kept.x[j] /= g;
    }
    out.points.push_back(kept);
    if (!in.values.empty()) out.values.push_back(value);
    return it->second;
  };

  // Facets in the plane (sorted vertex indices): those cut from a cell
  // above, and those of cells below, with the cell and its off vertex's
  // position.
  struct LowerFacet {
    std::array<uint32_t, kMaxDim> facet;
    size_t cell;
    int off;
  };
  absl::flat_hash_set<std::array<uint32_t, kMaxDim>> upper_facets;
  std::vector<LowerFacet> lower_facets;
  auto emit = [&](std::array<uint32_t, kMaxDim> cell, size_t parent) {
    out.cells.insert(out.cells.end(), cell.begin(), cell.begin() + d);
    if (!in.level.empty()) {
      out.level.push_back(in.level[parent]);
      out.diamond_class.push_back(in.diamond_class[parent]);
    }
  };
  auto parity = [&](const std::array<int, kMaxDim + 1>& row_column) {
    int inversions = 0;
    for (int x = 0; x <= d; ++x) {
      for (int y = x + 1; y <= d; ++y) inversions += row_column[x] > row_column[y];
    }
    return inversions % 2 == 0 ? 1 : -1;
  };
  const size_t num_cells = in.cells.size() / (d + 1);
  // (-1)^(k + d) for the cut coordinate k (1-based) of a d-simplex.
  const int axis_sign = ((col + 1 + d) % 2 == 0) ? 1 : -1;
  for (size_t t = 0; t < num_cells; ++t) {
    const uint32_t* s = &in.cells[t * (d + 1)];
    // A and B as (vertex, position in the simplex), sorted by vertex.
    std::array<std::pair<uint32_t, int>, kMaxDim + 1> below, over;
    int na = 0, nb = 0, on_plane = 0;
    for (int i = 0; i <= d; ++i) {
      (above(s[i]) ? over[nb++] : below[na++]) = {s[i], i};
      on_plane += h[s[i]] == 0;
    }
    std::sort(below.begin(), below.begin() + na);
    std::sort(over.begin(), over.begin() + nb);
    // A facet in the plane: cut from the cell above it (whose section it
    // is); kept aside from the cell below, for when no cell is above it
    // (the mesh's boundary there).
    if (on_plane == d && (nb == 0 || nb == 1)) {
      std::array<uint32_t, kMaxDim> facet{};
      if (nb == 1) {
        // The d vertices below are those on the plane.
        for (int x = 0; x < d; ++x) facet[x] = below[x].first;
        upper_facets.insert(facet);
      } else {
        // The off vertex is the one below the plane; the rest, sorted.
        int off = 0;
        for (int x = 0; x <= d; ++x) {
          if (h[below[x].first] != 0) off = x;
        }
        for (int x = 0, y = 0; x <= d; ++x) {
          if (x != off) facet[y++] = below[x].first;
        }
        lower_facets.push_back({facet, t, below[off].second});
      }
    }
    if (na == 0 || nb == 0) continue;
    const int steps = na + nb - 2;
    // Each path: the steps along A are the set bits of `path`.
    for (unsigned path = 0; path < (1u << steps); ++path) {
      if (std::popcount(path) != na - 1) continue;
      std::array<uint32_t, kMaxDim> cell;
      std::array<int, kMaxDim + 1> row_column;  // S's vertex position per row
      int i = 0, j = 0;
      cell[0] = point_of(below[0].first, over[0].first);
      row_column[0] = below[0].second;
      for (int step = 0; step < steps; ++step) {
        if ((path >> step) & 1u) {
          row_column[step + 1] = below[++i].second;
        } else {
          row_column[step + 1] = over[++j].second;
        }
        cell[step + 1] = point_of(below[i].first, over[j].first);
      }
      if (!error.ok()) return error;
      row_column[d] = over[0].second;  // q = B_0
      bool repeated = false;
      for (int x = 0; x < d && !repeated; ++x) {
        for (int y = x + 1; y < d; ++y) repeated = repeated || cell[x] == cell[y];
      }
      if (repeated) continue;
      if (parity(row_column) * axis_sign < 0) std::swap(cell[d - 2], cell[d - 1]);
      emit(cell, t);
    }
  }
  // The facets with no cell above: their own section, oriented as the
  // staircase's with q the off vertex, now below (q_k - c < 0).
  for (const LowerFacet& f : lower_facets) {
    if (upper_facets.contains(f.facet)) continue;
    const uint32_t* s = &in.cells[f.cell * (d + 1)];
    std::array<uint32_t, kMaxDim> cell;
    std::array<int, kMaxDim + 1> row_column;
    for (int x = 0; x < d; ++x) {
      cell[x] = point_of(f.facet[x], f.facet[x]);
      row_column[x] = static_cast<int>(std::find(s, s + d + 1, f.facet[x]) - s);
    }
    row_column[d] = f.off;
    if (!error.ok()) return error;
    if (-parity(row_column) * axis_sign < 0) std::swap(cell[d - 2], cell[d - 1]);
    emit(cell, f.cell);
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<int> ParseAxisName(std::string_view name, int dim) {
  int axis = -1;
  if (name.size() == 1 && std::string_view("xyzt").find(name[0]) != std::string_view::npos) {
    axis = static_cast<int>(std::string_view("xyzt").find(name[0]));
  } else if (!name.empty() && name.size() <= 2 &&
             std::all_of(name.begin(), name.end(),
                         [](unsigned char c) { return std::isdigit(c) != 0; })) {
    axis = std::atoi(std::string(name).c_str()) - 1;
  } else {
    return absl::InvalidArgumentError(
        absl::StrCat("axis '", std::string(name), "' is not 1..", dim, " or x, y, z, t"));
  }
  if (axis < 0 || axis >= dim) {
    return absl::InvalidArgumentError(absl::StrCat("axis ", axis + 1, " is outside 1..", dim,
                                                   " for a mesh of dim ", dim));
  }
  return axis;
}

absl::StatusOr<AxisCut> ParseAxisCut(std::string_view text, int dim) {
  auto bad = [&](std::string_view why) {
    return absl::InvalidArgumentError(absl::StrCat("slice '", std::string(text), "': ", std::string(why)));
  };
  const size_t eq = text.find('=');
  if (eq == std::string_view::npos) return bad("expected AXIS=VALUE, for example t=0.5");
  const std::string_view name = text.substr(0, eq), number = text.substr(eq + 1);
  AxisCut cut;
  absl::StatusOr<int> axis = ParseAxisName(name, dim);
  if (!axis.ok()) return bad(std::string(axis.status().message()));
  cut.axis = *axis;
  // A decimal: digits, optionally a point and at most 9 more digits.
  const size_t point = number.find('.');
  const std::string_view whole = number.substr(0, point);
  const std::string_view frac =
      point == std::string_view::npos ? std::string_view() : number.substr(point + 1);
  auto digits = [](std::string_view s) {
    return std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
  };
  if ((whole.empty() && frac.empty()) || !digits(whole) || !digits(frac) || whole.size() > 2) {
    return bad(absl::StrCat("value '", std::string(number), "' is not a decimal number in [0, 1]"));
  }
  if (frac.size() > 9) return bad("the value has more than 9 digits after the point");
  int64_t n = whole.empty() ? 0 : std::atoll(std::string(whole).c_str());
  int64_t m = 1;
  for (char c : frac) {
    n = n * 10 + (c - '0');
    m *= 10;
  }
  if (n > m) return bad(absl::StrCat("value ", std::string(number), " is outside [0, 1]"));
  const int64_t g = std::max<int64_t>(1, static_cast<int64_t>(Gcd(n, m)));
  cut.numerator = n / g;
  cut.denominator = m / g;
  return cut;
}

absl::StatusOr<PointMesh> SliceMesh(const SimplexMesh& mesh, const std::vector<AxisCut>& cuts,
                                    const std::vector<float>& values) {
  const int d = mesh.dim;
  if (cuts.empty() || static_cast<int>(cuts.size()) >= d) {
    return absl::InvalidArgumentError(absl::StrCat(
        "a mesh of dim ", d, " takes 1 to ", d - 1, " slices, not ", cuts.size()));
  }
  if (!values.empty() && values.size() != mesh.num_vertices()) {
    return absl::InvalidArgumentError(absl::StrCat("the values have ", values.size(),
                                                   " entries for ", mesh.num_vertices(),
                                                   " vertices"));
  }
  Stage stage;
  stage.dim = d;
  for (int k = 0; k < d; ++k) stage.axes.push_back(k);
  stage.points.resize(mesh.num_vertices());
  for (size_t v = 0; v < stage.points.size(); ++v) {
    for (int k = 0; k < d; ++k) stage.points[v].x[k] = mesh.coords[v * d + k];
    stage.points[v].w = i128{1} << mesh.grid;
  }
  stage.cells = mesh.simplices;
  if (!mesh.level.empty() && mesh.diamond_class.size() == mesh.level.size()) {
    stage.level = mesh.level;
    stage.diamond_class = mesh.diamond_class;
  }
  stage.values.assign(values.begin(), values.end());
  std::vector<bool> used(d, false);
  for (const AxisCut& cut : cuts) {
    if (cut.axis < 0 || cut.axis >= d) {
      return absl::InvalidArgumentError(
          absl::StrCat("slice axis ", cut.axis + 1, " is outside 1..", d));
    }
    if (used[cut.axis]) {
      return absl::InvalidArgumentError(absl::StrCat("slice axis ", cut.axis + 1, " is cut twice"));
    }
    if (cut.denominator <= 0 || cut.numerator < 0 || cut.numerator > cut.denominator) {
      return absl::InvalidArgumentError(absl::StrCat("slice value ", cut.numerator, "/",
                                                     cut.denominator, " is outside [0, 1]"));
    }
    used[cut.axis] = true;
    const int col = static_cast<int>(
        std::find(stage.axes.begin(), stage.axes.end(), cut.axis) - stage.axes.begin());
    Stage next;
    if (absl::Status st = CutOnce(stage, col, cut.numerator, cut.denominator, next); !st.ok()) {
      return st;
    }
    stage = std::move(next);
  }
  PointMesh out;
  out.dim = stage.dim;
  out.points.reserve(stage.points.size() * stage.dim);
  for (const ExactPoint& p : stage.points) {
    for (int k = 0; k < stage.dim; ++k) {
      out.points.push_back(static_cast<double>(static_cast<long double>(p.x[k]) /
                                               static_cast<long double>(p.w)));
    }
  }
  out.cells = std::move(stage.cells);
  out.level = std::move(stage.level);
  out.diamond_class = std::move(stage.diamond_class);
  out.values.assign(stage.values.begin(), stage.values.end());
  return out;
}

}  // namespace diamesh
