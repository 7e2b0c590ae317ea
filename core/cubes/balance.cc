#include "core/cubes/balance.h"

#include <algorithm>
#include <bit>
#include <functional>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/util/huge_page_vector.h"
#include "core/util/radix_sort.h"
#include "core/util/recent_keys.h"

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

// Sorts the level-l codes v (below 2^key_bits) and drops repeats.
// [in,out] scratch, spare: reused between calls.
void SortUnique(int key_bits, Level& v, HugeBuffer<uint64_t>& scratch, Level& spare) {
  scratch.Grow(v.size());
  spare.clear();
  spare.reserve(v.size());
  RadixSortInRuns(v.data(), scratch.data(), v.size(), key_bits, [](uint64_t code) { return code; },
                  [&](const uint64_t* run, size_t m) {
                    for (size_t r = 0; r < m; ++r) {
                      if (spare.empty() || spare.back() != run[r]) spare.push_back(run[r]);
                    }
                  });
  v.swap(spare);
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
  HugeBuffer<uint64_t> scratch;
  Level spare;
  for (int l = max_level - 1; l >= 0; --l) {
    SortUnique(d * l, split[l], scratch, spare);
    if (l > 0) {
      for (uint64_t p : split[l]) split[l - 1].push_back(p >> d);
    }
  }
  return split;
}

// Appends the leaves under the split node (level, code) at pos, in Morton
// order. cursor[l]: the next split node of level l in that order.
void EmitLeaves(int d, const std::vector<Level>& split, std::vector<size_t>& cursor,
                int level, uint64_t code, const Point& pos, std::vector<Cube>& out) {
  const int child_level = level + 1;
  const Level* finer = child_level < static_cast<int>(split.size()) ? &split[child_level] : nullptr;
  Point base{};
  for (int k = 0; k < d; ++k) base[k] = 2 * pos[k];
  for (unsigned j = 0; j < (1u << d); ++j) {
    Cube child{child_level, base};
    for (int k = 0; k < d; ++k) child.pos[k] += (j >> k) & 1u;
    const uint64_t child_code = (code << d) | j;
    if (finer != nullptr && cursor[child_level] < finer->size() &&
        (*finer)[cursor[child_level]] == child_code) {
      ++cursor[child_level];
      EmitLeaves(d, split, cursor, child_level, child_code, child.pos, out);
    } else {
      out.push_back(child);
    }
  }
}

}  // namespace

CubeMesh Balance(const CubeMesh& mesh, Connectivity connect) {
  CubeMesh out;
  Balancer().Run(mesh, connect, out);
  return out;
}

CountEstimate Balancer::Run(const CubeMesh& mesh, Connectivity connect, CubeMesh& out,
                           uint64_t max_cubes) {
  const int d = mesh.dim;
  const int max_level = MaxLevelOf(mesh);
  const int max_axes = MaxOffsetAxes(d, connect);
  // split[l]: the level-l split nodes, first the leaves' parents (their
  // repeats are consecutive in Morton order).
  std::vector<Level>& split = split_;
  split.resize(std::max(max_level, 1));
  for (Level& v : split) v.clear();  // keeps the capacity
  for (const Cube& c : mesh.cubes) {
    if (c.level > 0) {
      const uint64_t parent = MortonEncode(d, c.level, c.pos) >> d;
      Level& v = split[c.level - 1];
      if (v.empty() || v.back() != parent) v.push_back(parent);
    }
  }
  // Level by level from the finest: each split node splits its parent and
  // its coarser neighbours. Those arrive mostly near each other, so a
  // cache of recent codes drops most repeats before the radix sort merges
  // the rest. Each split node replaces one leaf by 2^d.
  out.dim = d;
  out.cubes.clear();
  const uint64_t per_split = (uint64_t{1} << d) - 1;
  uint64_t leaves = 1;
  for (int l = max_level - 1; l >= 0; --l) {
    Level& here = split[l];
    // The finest level holds only leaf parents: sorted already when the
    // leaves are in Morton order.
    if (l < max_level - 1 || !std::is_sorted(here.begin(), here.end(), std::less_equal<>())) {
      SortUnique(d * l, here, scratch_, spare_);
    }
    leaves = SaturatingAdd(leaves, SaturatingMul(here.size(), per_split));
    if (leaves > max_cubes) return {leaves, CountEstimate::kAtLeast};
    if (l == 0) break;
    Level& coarser = split[l - 1];
    const AxisMasks masks(d, l - 1);
    recent_.Reset(here.size() * 2, ~uint64_t{0});
    auto add = [&](uint64_t q) {
      uint64_t& seen = recent_.Slot(q);
      if (seen != q) {
        seen = q;
        coarser.push_back(q);
      }
    };
    for (uint64_t p : here) {
      add(p >> d);
      ForEachCoarseNeighbour(d, max_axes, masks, p, add);
    }
  }
  ReserveOnHugePages(out.cubes, leaves);
  if (split[0].empty()) {
    out.cubes.push_back(Cube{0, Point{}});
  } else {
    std::vector<size_t> cursor(split.size(), 0);
    cursor[0] = 1;
    EmitLeaves(d, split, cursor, 0, 0, Point{}, out.cubes);
  }
  return {out.cubes.size(), CountEstimate::kExact};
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
