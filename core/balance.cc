#include "core/balance.h"

#include <algorithm>
#include <bit>
#include <vector>

#include "absl/strings/str_cat.h"

namespace diamesh {

std::string_view ConnectivityName(Connectivity c) {
  switch (c) {
    case Connectivity::kFace: return "face";
    case Connectivity::kEdge: return "edge";
    case Connectivity::kVertex: return "vertex";
  }
  return "?";
}

std::optional<Connectivity> ParseConnectivity(std::string_view name) {
  if (name == "face") return Connectivity::kFace;
  if (name == "edge") return Connectivity::kEdge;
  if (name == "vertex") return Connectivity::kVertex;
  return std::nullopt;
}

int ContactDimension(int d, const Cube& a, const Cube& b) {
  const int top = std::max(a.level, b.level);
  int dim = 0;
  for (int k = 0; k < d; ++k) {
    const int64_t alo = int64_t{a.pos[k]} << (top - a.level);
    const int64_t ahi = alo + (int64_t{1} << (top - a.level));
    const int64_t blo = int64_t{b.pos[k]} << (top - b.level);
    const int64_t bhi = blo + (int64_t{1} << (top - b.level));
    const int64_t overlap = std::min(ahi, bhi) - std::max(alo, blo);
    if (overlap < 0) return -1;
    if (overlap > 0) ++dim;
  }
  return dim;
}

namespace {

using Level = std::vector<uint64_t>;

void SortUnique(Level& v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}

// Morton-code arithmetic at one level: the bits of axis k of a code.
struct AxisMasks {
  uint64_t axis[kMaxDim] = {};
  AxisMasks(int d, int level) {
    for (int k = 0; k < d; ++k) {
      for (int b = 0; b < level; ++b) axis[k] |= uint64_t{1} << (b * d + k);
    }
  }
};

// Largest popcount of the neighbour offset for the connectivity.
int MaxOffsetAxes(int d, Connectivity c) {
  return c == Connectivity::kFace ? 1 : c == Connectivity::kEdge ? d - 1 : d;
}

// Calls visit(q) for each neighbour q, at level-1, of the split node p at
// level (level >= 1) that lies on p's side of p's parent.
template <typename Visit>
void ForEachCoarseNeighbour(int d, int max_axes, const AxisMasks& masks,
                            uint64_t p, Visit&& visit) {
  const uint64_t a = p >> d;
  const unsigned upper = static_cast<unsigned>(p & ((uint64_t{1} << d) - 1));
  uint64_t moved[kMaxDim];
  unsigned valid = 0;
  for (int k = 0; k < d; ++k) {
    const uint64_t m = masks.axis[k];
    const uint64_t cb = a & m;
    if ((upper >> k) & 1u) {
      if (cb == m) continue;  // on the upper domain boundary
      moved[k] = ((cb | ~m) + (uint64_t{1} << k)) & m;
    } else {
      if (cb == 0) continue;  // on the lower domain boundary
      moved[k] = (cb - (uint64_t{1} << k)) & m;
    }
    valid |= 1u << k;
  }
  for (unsigned w = valid; w != 0; w = (w - 1) & valid) {
    if (std::popcount(w) > max_axes) continue;
    uint64_t q = a;
    for (unsigned rest = w; rest != 0; rest &= rest - 1) {
      const int k = std::countr_zero(rest);
      q = (q & ~masks.axis[k]) | moved[k];
    }
    visit(q);
  }
}

// split[l]: the sorted codes of the level-l ancestors of the leaves.
std::vector<Level> AncestorSets(const CubeMesh& mesh, int max_level) {
  const int d = mesh.dim;
  std::vector<Level> split(std::max(max_level, 1));
  for (const Cube& c : mesh.cubes) {
    if (c.level > 0) {
      split[c.level - 1].push_back(MortonEncode(d, c.level, c.pos) >> d);
    }
  }
  // Parents of split nodes are split.
  for (int l = max_level - 1; l >= 0; --l) {
    SortUnique(split[l]);
    if (l > 0) {
      for (uint64_t p : split[l]) split[l - 1].push_back(p >> d);
    }
  }
  return split;
}

void EmitLeaves(int d, const std::vector<Level>& split,
                std::vector<size_t>& cursor, int level, uint64_t code,
                const Point& pos, std::vector<Cube>& out) {
  if (level < static_cast<int>(split.size()) &&
      cursor[level] < split[level].size() &&
      split[level][cursor[level]] == code) {
    ++cursor[level];
    for (unsigned j = 0; j < (1u << d); ++j) {
      Point child{};
      for (int k = 0; k < d; ++k) child[k] = 2 * pos[k] + ((j >> k) & 1u);
      EmitLeaves(d, split, cursor, level + 1, (code << d) | j, child, out);
    }
  } else {
    out.push_back(Cube{level, pos});
  }
}

}  // namespace

CubeMesh Balance(const CubeMesh& mesh, Connectivity connect) {
  const int d = mesh.dim;
  const int max_level = MaxLevelOf(mesh);
  const int max_axes = MaxOffsetAxes(d, connect);
  std::vector<Level> split(std::max(max_level, 1));
  for (const Cube& c : mesh.cubes) {
    if (c.level > 0) {
      split[c.level - 1].push_back(MortonEncode(d, c.level, c.pos) >> d);
    }
  }
  for (int l = max_level - 1; l >= 1; --l) {
    SortUnique(split[l]);
    Level& coarser = split[l - 1];
    const AxisMasks masks(d, l - 1);
    for (uint64_t p : split[l]) {
      coarser.push_back(p >> d);
      ForEachCoarseNeighbour(d, max_axes, masks, p,
                             [&](uint64_t q) { coarser.push_back(q); });
    }
  }
  SortUnique(split[0]);
  CubeMesh out{d, {}};
  out.cubes.reserve(mesh.cubes.size());
  std::vector<size_t> cursor(split.size(), 0);
  EmitLeaves(d, split, cursor, 0, 0, Point{}, out.cubes);
  return out;
}

std::optional<std::string> FindUnbalancedPair(const CubeMesh& mesh,
                                              Connectivity connect) {
  const int d = mesh.dim;
  const int max_level = MaxLevelOf(mesh);
  const int max_axes = MaxOffsetAxes(d, connect);
  const std::vector<Level> split = AncestorSets(mesh, max_level);
  auto is_split = [&](int level, uint64_t code) {
    return level < static_cast<int>(split.size()) &&
           std::binary_search(split[level].begin(), split[level].end(), code);
  };
  for (int l = max_level - 1; l >= 1; --l) {
    const AxisMasks masks(d, l - 1);
    for (uint64_t p : split[l]) {
      std::optional<uint64_t> bad;
      ForEachCoarseNeighbour(d, max_axes, masks, p, [&](uint64_t q) {
        if (!bad && !is_split(l - 1, q)) bad = q;
      });
      if (!bad) continue;
      // The leaf containing the unsplit neighbour: its deepest ancestor
      // whose parent is split.
      int cl = l - 1;
      uint64_t cc = *bad;
      while (cl > 0 && !is_split(cl - 1, cc >> d)) {
        cc >>= d;
        --cl;
      }
      const Cube coarse{cl, MortonDecode(d, cl, cc)};
      const int min_contact = MinContactDimension(d, connect);
      for (const Cube& c : mesh.cubes) {
        if (c.level >= cl + 2 && ContactDimension(d, c, coarse) >= min_contact) {
          return absl::StrCat("cube ", CubeToString(d, coarse), " and cube ",
                              CubeToString(d, c), " are ",
                              std::string(ConnectivityName(connect)),
                              "-neighbours whose levels differ by more than one");
        }
      }
      return absl::StrCat("cube ", CubeToString(d, coarse),
                          " has a ", std::string(ConnectivityName(connect)),
                          "-neighbour two or more levels finer");
    }
  }
  return std::nullopt;
}

}  // namespace diamesh
