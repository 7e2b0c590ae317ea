#include "core/grid/cube_mesh.h"

#include <algorithm>
#include <numeric>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/util/radix_sort.h"

namespace diamesh {

int MaxLevelOf(const CubeMesh& mesh) {
  int m = 0;
  for (const Cube& c : mesh.cubes) m = std::max(m, c.level);
  return m;
}

std::string CubeToString(int d, const Cube& c) {
  std::vector<uint32_t> p(c.pos.begin(), c.pos.begin() + d);
  return absl::StrCat("level ", c.level, " position ", absl::StrJoin(p, " "));
}

std::optional<std::pair<size_t, std::string>> FindRangeError(
    const CubeMesh& mesh) {
  const int d = mesh.dim;
  for (size_t i = 0; i < mesh.cubes.size(); ++i) {
    const Cube& c = mesh.cubes[i];
    if (c.level < 0 || c.level > MaxLevel(d)) {
      return std::make_pair(
          i, absl::StrCat("level ", c.level, " is outside [0, ", MaxLevel(d),
                          "], the supported range for dim ", d));
    }
    for (int k = 0; k < d; ++k) {
      if (c.pos[k] >= (uint64_t{1} << c.level)) {
        return std::make_pair(
            i, absl::StrCat("index ", c.pos[k], " on axis ", k + 1,
                            " is outside [0, 2^", c.level, ") for level ",
                            c.level));
      }
    }
    for (int k = d; k < kMaxDim; ++k) {
      if (c.pos[k] != 0) {
        return std::make_pair(i, std::string("position has more than dim axes"));
      }
    }
  }
  return std::nullopt;
}

namespace {

// The cubes' anchor keys at max_level, and the indices in Morton order:
// by key, ties in input order (a valid mesh has none). Empty `order` when
// the cubes are in that order already (Balance, RefineWhile, the
// generators and ReadCubes write it). Linear: an is_sorted pass, or a
// radix sort of (key, index) pairs.
struct MortonOrder {
  std::vector<uint64_t> key;
  std::vector<size_t> order;
};

MortonOrder MortonOrderOf(const CubeMesh& mesh, int max_level) {
  const int d = mesh.dim;
  const size_t n = mesh.cubes.size();
  MortonOrder m;
  m.key.resize(n);
  bool sorted = true;
  for (size_t i = 0; i < n; ++i) {
    m.key[i] = AnchorKey(d, max_level, mesh.cubes[i]);
    if (i > 0 && m.key[i] < m.key[i - 1]) sorted = false;
  }
  if (sorted) return m;
  m.order.reserve(n);
  if (n < (size_t{1} << 32)) {
    std::vector<KeyValue> items(n), scratch(n);
    for (size_t i = 0; i < n; ++i) items[i] = {m.key[i], static_cast<uint32_t>(i)};
    RadixSortInRuns(items.data(), scratch.data(), n, d * max_level,
                    [&](const KeyValue* run, size_t k) {
                      for (size_t r = 0; r < k; ++r) m.order.push_back(run[r].value);
                    });
  } else {
    m.order.resize(n);
    std::iota(m.order.begin(), m.order.end(), 0);
    std::stable_sort(m.order.begin(), m.order.end(),
                     [&](size_t a, size_t b) { return m.key[a] < m.key[b]; });
  }
  return m;
}

}  // namespace

std::optional<TilingError> FindTilingError(const CubeMesh& mesh) {
  const int d = mesh.dim;
  const int max_level = MaxLevelOf(mesh);
  const size_t n = mesh.cubes.size();
  if (n == 0) {
    return TilingError{TilingError::kGap, 0, 0, "the mesh has no cubes"};
  }
  // Each cube covers a contiguous interval of anchor keys at max_level; the
  // cubes tile the domain iff the sorted intervals are contiguous from 0 to
  // 2^(d*max_level). d*max_level <= 64, so the end may be 2^64: count in
  // 128 bits.
  const MortonOrder morton = MortonOrderOf(mesh, max_level);
  const std::vector<uint64_t>& start = morton.key;
  auto at = [&](size_t r) { return morton.order.empty() ? r : morton.order[r]; };
  auto size_of = [&](size_t i) {
    return static_cast<unsigned __int128>(1)
           << (d * (max_level - mesh.cubes[i].level));
  };
  unsigned __int128 expect = 0;
  for (size_t r = 0; r < n; ++r) {
    const size_t i = at(r);
    if (start[i] < expect) {
      const size_t prev = at(r - 1);
      return TilingError{TilingError::kOverlap, i, prev,
                         absl::StrCat("cube ", CubeToString(d, mesh.cubes[i]),
                                      " overlaps cube ",
                                      CubeToString(d, mesh.cubes[prev]))};
    }
    if (start[i] > expect) {
      return TilingError{
          TilingError::kGap, i, i,
          absl::StrCat("the cubes leave a gap before cube ",
                       CubeToString(d, mesh.cubes[i]),
                       ": they do not tile the domain")};
    }
    expect = start[i] + size_of(i);
  }
  const unsigned __int128 total = static_cast<unsigned __int128>(1)
                                  << (d * max_level);
  if (expect != total) {
    const size_t last = at(n - 1);
    return TilingError{TilingError::kGap, last, last,
                       absl::StrCat("the cubes leave a gap after cube ",
                                    CubeToString(d, mesh.cubes[last]),
                                    ": they do not tile the domain")};
  }
  return std::nullopt;
}

absl::Status ValidateCubeMesh(const CubeMesh& mesh) {
  if (!IsSupportedDim(mesh.dim)) {
    return absl::InvalidArgumentError(
        absl::StrCat("dim ", mesh.dim, " is outside the supported range [",
                     kMinDim, ", ", kMaxDim, "]"));
  }
  if (auto e = FindRangeError(mesh)) {
    return absl::InvalidArgumentError(
        absl::StrCat("cube ", e->first, ": ", e->second));
  }
  if (auto e = FindTilingError(mesh)) {
    return absl::InvalidArgumentError(e->message);
  }
  return absl::OkStatus();
}

std::vector<size_t> MortonPermutation(const CubeMesh& mesh) {
  return MortonOrderOf(mesh, MaxLevelOf(mesh)).order;
}

void SortMorton(CubeMesh& mesh) {
  const std::vector<size_t> order = MortonPermutation(mesh);
  if (order.empty()) return;
  std::vector<Cube> sorted(mesh.cubes.size());
  for (size_t r = 0; r < sorted.size(); ++r) sorted[r] = mesh.cubes[order[r]];
  mesh.cubes = std::move(sorted);
}

Cube ChildCube(int d, const Cube& c, unsigned j) {
  Cube child;
  child.level = c.level + 1;
  for (int k = 0; k < d; ++k) child.pos[k] = 2 * c.pos[k] + ((j >> k) & 1u);
  return child;
}

namespace {
void RefineRecursive(int d, int max_level,
                     const std::function<bool(const Cube&)>& refine,
                     const Cube& c, std::vector<Cube>& out) {
  if (c.level < max_level && refine(c)) {
    for (unsigned j = 0; j < (1u << d); ++j) {
      RefineRecursive(d, max_level, refine, ChildCube(d, c, j), out);
    }
  } else {
    out.push_back(c);
  }
}
}  // namespace

absl::StatusOr<CubeMesh> RefineWhile(
    int d, int max_level, const std::function<bool(const Cube&)>& refine) {
  if (!IsSupportedDim(d)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "dim ", d, " is outside the supported range [", kMinDim, ", ", kMaxDim,
        "]"));
  }
  if (max_level < 0 || max_level > MaxLevel(d)) {
    return absl::InvalidArgumentError(
        absl::StrCat("level ", max_level, " is outside [0, ", MaxLevel(d),
                     "], the supported range for dim ", d));
  }
  CubeMesh mesh{d, {}};
  RefineRecursive(d, max_level, refine, Cube{}, mesh.cubes);
  return mesh;
}

}  // namespace diamesh
