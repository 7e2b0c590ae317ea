#include "core/hierarchy/diamond_hierarchy.h"

#include <algorithm>
#include <optional>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/grid/grid_bits.h"
#include "core/util/radix_sort.h"

namespace diamesh {
namespace {

std::string PointToString(int d, const Point& p) {
  return absl::StrCat("(", absl::StrJoin(p.begin(), p.begin() + d, " "), ")");
}


// Sets the mask bits of every part of child made by its parent in slot
// (Diamond::ParentSlot): all of that parent's sectors inside the domain.
void SetPartsOfSlot(const Diamond& child, int slot, uint8_t* mask) {
  if (child.cls() == 0) {
    SetMaskBit(mask, slot);
    return;
  }
  const int d = child.dim();
  const Point& c = child.centre();
  const int i = child.cls();
  const int64_t h = int64_t{1} << child.scale();
  const int64_t top = int64_t{1} << child.grid();
  int even[kMaxDim];
  int ne = 0;
  for (int k = 0; k < d; ++k) {
    if (!((child.odd_axes() >> k) & 1u)) even[ne++] = k;
  }
  const int r = slot >> 1;
  const int side = slot & 1;
  for (unsigned signs = 0; signs < (1u << (i - 1)); ++signs) {
    bool inside = true;
    int bit = 0;
    for (int e = 0; e < ne; ++e) {
      if (e == r) continue;
      const int64_t v = int64_t{c[even[e]]} + (((signs >> bit) & 1u) ? h : -h);
      inside = inside && v >= 0 && v <= top;
      ++bit;
    }
    if (inside) SetMaskBit(mask, ((2 * r + side) << (i - 1)) | static_cast<int>(signs));
  }
}

// Bits of a parent slot (< 2d <= 12) in a packed (child key, slot) pair.
constexpr int kSlotBits = 4;

}  // namespace

absl::StatusOr<DiamondHierarchy> DiamondHierarchy::Create(int d, int grid) {
  if (!IsSupportedDim(d)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "dim ", d, " is outside the supported range [", kMinDim, ", ", kMaxDim, "]"));
  }
  if (grid < 1 || grid > MaxGridLevel(d)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "level ", grid, " is outside [1, ", MaxGridLevel(d), "] for dim ", d));
  }
  DiamondHierarchy h;
  h.d_ = d;
  h.grid_ = grid;
  return h;
}

absl::StatusOr<DiamondHierarchy> DiamondHierarchy::FromRefined(int d, int grid,
                                                              const std::vector<Point>& refined) {
  absl::StatusOr<DiamondHierarchy> h = Create(d, grid);
  if (!h.ok()) return h.status();
  if (refined.size() >= (size_t{1} << 32)) {  // the radix sort's count range
    return absl::ResourceExhaustedError(
        absl::StrCat(refined.size(), " refined diamonds: the limit is 2^32 - 1"));
  }
  std::vector<uint64_t> keys;
  keys.reserve(refined.size());
  for (const Point& c : refined) {
    const auto dm = Diamond::FromCentre(d, grid, c);
    if (!dm || (dm->cls() == d - 1 && dm->scale() == 0)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "point ", PointToString(d, c), " is not the centre of a refinable diamond of the grid"));
    }
    keys.push_back(CentreKey(d, c));
  }
  h->sorted_ = SortedDistinctKeys(std::move(keys), d * (grid + 1));
  // The closure check probes 2d parents per diamond. When the set is dense
  // in its grid (a bitmap of the grid costs at most 8 bytes per diamond), a
  // bitmap answers them from the caches; searches of the sorted keys miss.
  std::optional<GridBits> dense;
  if (GridBits::PointCount(d, grid) <= 64 * static_cast<uint64_t>(refined.size())) {
    dense.emplace(d, grid);
    for (const Point& c : refined) dense->Set(c);
  }
  for (const Point& c : refined) {
    absl::Status missing;
    Diamond::FromCentre(d, grid, c)->ForEachParent([&](const Point& p) {
      if (missing.ok() && !(dense ? dense->Test(p) : h->IsRefined(p))) {
        missing = absl::InvalidArgumentError(absl::StrCat(
            "the refined set is not closed: diamond ", PointToString(d, c),
            " is refined but its parent ", PointToString(d, p), " is not"));
      }
    });
    if (!missing.ok()) return missing;
  }
  return h;
}

bool DiamondHierarchy::IsRefined(const Point& c) const {
  if (!sorted_.empty()) return std::binary_search(sorted_.begin(), sorted_.end(), CentreKey(d_, c));
  return refined_.contains(PackPoint(d_, c));
}

void DiamondHierarchy::ToHashForm() {
  refined_.reserve(sorted_.size());
  for (uint64_t key : sorted_) refined_.insert(PackPoint(d_, CentreOfKey(d_, key)));
  sorted_ = {};
}

Point DiamondHierarchy::Root() const {
  Point c{};
  for (int k = 0; k < d_; ++k) c[k] = uint32_t{1} << (grid_ - 1);
  return c;
}

absl::StatusOr<std::vector<Point>> DiamondHierarchy::Refine(const Point& c) {
  const auto dm = Diamond::FromCentre(d_, grid_, c);
  if (!dm) {
    return absl::InvalidArgumentError(absl::StrCat(
        "point ", PointToString(d_, c), " is not the centre of a diamond of the grid"));
  }
  if (dm->cls() == d_ - 1 && dm->scale() == 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "diamond ", PointToString(d_, c), " is at the finest scale and cannot be refined"));
  }
  ToHashForm();
  std::vector<Point> done;
  std::vector<std::pair<Point, bool>> stack;
  RefineWithClosure(
      d_, grid_, c, [&](const Point& p) { return IsRefined(p); },
      [&](const Diamond& p) {
        refined_.insert(PackPoint(d_, p.centre()));
        done.push_back(p.centre());
      },
      stack);
  return done;
}

absl::Status DiamondHierarchy::Coarsen(const Point& c) {
  ToHashForm();
  const auto dm = Diamond::FromCentre(d_, grid_, c);
  if (!dm || !refined_.contains(PackPoint(d_, c))) {
    return absl::FailedPreconditionError(
        absl::StrCat("diamond ", PointToString(d_, c), " is not refined"));
  }
  for (const Point& child : dm->Children()) {
    if (refined_.contains(PackPoint(d_, child))) {
      return absl::FailedPreconditionError(absl::StrCat(
          "diamond ", PointToString(d_, c), " has a refined child ",
          PointToString(d_, child), "; coarsen it first"));
    }
  }
  refined_.erase(PackPoint(d_, c));
  return absl::OkStatus();
}

std::vector<Point> DiamondHierarchy::RefinedCentres() const {
  std::vector<Point> out;
  out.reserve(num_refined());
  for (uint64_t key : sorted_) out.push_back(CentreOfKey(d_, key));
  for (uint64_t key : refined_) out.push_back(UnpackPoint(d_, key));
  return out;
}

Mask DiamondHierarchy::MaskOf(const Point& c) const {
  Mask mask{};
  const auto dm = Diamond::FromCentre(d_, grid_, c);
  if (!dm || IsRefined(c)) return mask;
  if (c == Root()) {
    for (int k = 0; k < d_; ++k) SetMaskBit(mask.data(), k);
    return mask;
  }
  for (const Point& p : dm->Parents()) {
    if (IsRefined(p)) SetPartsOfSlot(*dm, dm->ParentSlot(p), mask.data());
  }
  return mask;
}

// By sorting, not hashing: the refined centres' keys are sorted, every
// (child, parent) pair of a refined parent is listed and sorted by the
// child's key, and one merge walk then drops the refined children and ORs
// each remaining child's parts from its group of refined parents. Hash
// probes of large hierarchies miss the cache on every access; these
// passes are sequential.
DiamondRecords DiamondHierarchy::Encode() const {
  const int d = d_;
  const int mask_bytes = MaskBytes(d);
  const int key_bits = d * (grid_ + 1);  // centres lie in [0, 2^grid]^d
  DiamondRecords out;
  out.dim = d;
  out.grid = grid_;
  const Point root = Root();
  if (!IsRefined(root)) {
    // Nothing is refined (refining anything refines the root first).
    out.keys.push_back(CentreKey(d, root));
    out.masks.assign(mask_bytes, 0);
    for (int k = 0; k < d; ++k) SetMaskBit(out.masks.data(), k);
    return out;
  }
  // The refined centres' keys, ascending.
  std::vector<uint64_t> hashed_keys;
  if (sorted_.empty()) {
    std::vector<uint64_t> keys;
    keys.reserve(refined_.size());
    for (uint64_t p : refined_) keys.push_back(CentreKey(d, UnpackPoint(d, p)));
    hashed_keys = SortedDistinctKeys(std::move(keys), key_bits);
  }
  const std::vector<uint64_t>& refined_keys = sorted_.empty() ? hashed_keys : sorted_;
  const size_t n = refined_keys.size();
  // (child key, parent slot) pairs of every refined parent, listed with the
  // parents in key order so that they are nearly sorted by child already.
  // Packed into one word when the key leaves room for the slot; the wide
  // form is for grids near MaxGridLevel.
  std::vector<uint64_t> packed;
  std::vector<KeyValue> wide;
  const bool pack = key_bits + kSlotBits <= 64;
  // 2(d - i) children for class i < d - 1, 2^d for class d - 1.
  if (pack) {
    packed.reserve(n * 2 * d);
  } else {
    wide.reserve(n * 2 * d);
  }
  for (const uint64_t key : refined_keys) {
    const Diamond dm = *Diamond::FromCentre(d, grid_, CentreOfKey(d, key));
    dm.ForEachChild([&](const Point& child, int slot) {
      const uint64_t ck = CentreKey(d, child);
      if (pack) {
        packed.push_back(ck << kSlotBits | static_cast<uint64_t>(slot));
      } else {
        wide.push_back({ck, static_cast<uint32_t>(slot)});
      }
    });
  }
  // One merge walk over the pairs in child order: a group of pairs is one
  // child; refined children are skipped, the others OR in their parents'
  // parts.
  size_t next_refined = 0;
  uint64_t group_key = ~uint64_t{0};
  bool group_refined = false;
  std::optional<Diamond> child;
  uint8_t* mask = nullptr;
  auto visit = [&](uint64_t key, int slot) {
    if (key != group_key) {
      group_key = key;
      while (next_refined < n && refined_keys[next_refined] < key) ++next_refined;
      group_refined = next_refined < n && refined_keys[next_refined] == key;
      if (group_refined) return;
      child = Diamond::FromCentre(d, grid_, CentreOfKey(d, key));
      out.keys.push_back(key);
      out.masks.resize(out.masks.size() + mask_bytes, 0);
      mask = &out.masks[out.masks.size() - mask_bytes];
    } else if (group_refined) {
      return;
    }
    SetPartsOfSlot(*child, slot, mask);
  };
  auto sort_and_walk = [&](auto& pairs, auto key_of, auto slot_of) {
    using Pair = std::decay_t<decltype(pairs[0])>;
    auto walk = [&](const Pair* run, size_t m) {
      for (size_t r = 0; r < m; ++r) visit(key_of(run[r]), slot_of(run[r]));
    };
    if (pairs.size() < (size_t{1} << 32)) {
      std::vector<Pair> scratch(pairs.size());
      RadixSortInRuns(pairs.data(), scratch.data(), pairs.size(), key_bits, key_of, walk);
    } else {  // beyond the radix sort's count range (2^(32-d) refined in 6D)
      std::stable_sort(pairs.begin(), pairs.end(),
                       [&](const Pair& a, const Pair& b) { return key_of(a) < key_of(b); });
      walk(pairs.data(), pairs.size());
    }
  };
  if (pack) {
    sort_and_walk(
        packed, [](uint64_t p) { return p >> kSlotBits; },
        [](uint64_t p) { return static_cast<int>(p & ((1u << kSlotBits) - 1)); });
  } else {
    sort_and_walk(
        wide, [](const KeyValue& p) { return p.key; },
        [](const KeyValue& p) { return static_cast<int>(p.value); });
  }
  return out;
}

absl::StatusOr<DiamondHierarchy> DiamondHierarchy::FromRecords(const DiamondRecords& records) {
  if (absl::Status st = ValidateRecords(records); !st.ok()) return st;
  absl::StatusOr<DiamondHierarchy> h = Create(records.dim, records.grid);
  if (!h.ok()) return h.status();
  const int d = records.dim;
  // The parent of each present part is refined.
  for (size_t r = 0; r < records.size(); ++r) {
    const Diamond dm = *Diamond::FromCentre(d, records.grid, CentreOfKey(d, records.keys[r]));
    const std::vector<Point> parents = dm.Parents();
    const uint8_t* mask = records.mask(r);
    auto has = [&](int bit) { return TestMaskBit(mask, bit); };
    if (dm.cls() == 0) {
      if (parents.empty()) continue;  // the root: its parts have no parent
      for (int k = 0; k < d; ++k) {
        if (has(k)) {
          if (absl::StatusOr<std::vector<Point>> st = h->Refine(parents[k]); !st.ok()) {
            return st.status();
          }
        }
      }
      continue;
    }
    const int i = dm.cls();
    int even[kMaxDim];
    int ne = 0;
    for (int k = 0; k < d; ++k) {
      if (!((dm.odd_axes() >> k) & 1u)) even[ne++] = k;
    }
    const int64_t s = int64_t{1} << dm.scale();
    for (int bit = 0; bit < (i << i); ++bit) {
      if (!has(bit)) continue;
      const int pair = bit >> (i - 1);
      Point p = dm.centre();
      p[even[pair / 2]] = static_cast<uint32_t>(p[even[pair / 2]] + ((pair & 1) ? s : -s));
      if (absl::StatusOr<std::vector<Point>> st = h->Refine(p); !st.ok()) return st.status();
    }
  }
  const DiamondRecords again = h->Encode();
  if (again.keys != records.keys || again.masks != records.masks) {
    return absl::InvalidArgumentError(
        "the records are not a diamond mesh: they are not the mesh of the "
        "hierarchy their refined parents define (a bisection triangulation "
        "of cubes refines diamonds inside single cubes)");
  }
  return h;
}

Point DiamondHierarchy::LocateLeaf(const std::array<double, kMaxDim>& x) const {
  const int d = d_;
  const double scale = static_cast<double>(uint64_t{1} << grid_);
  double px[kMaxDim];
  for (int k = 0; k < d; ++k) px[k] = std::clamp(x[k], 0.0, 1.0) * scale;
  // Barycentric test with a small tolerance: x is inside or on s.
  auto contains = [&](const SimplexPoints& s) {
    double a[kMaxDim][kMaxDim + 1];
    for (int r = 0; r < d; ++r) {
      for (int c = 0; c < d; ++c) a[r][c] = static_cast<double>(s[c + 1][r]) - s[0][r];
      a[r][d] = px[r] - s[0][r];
    }
    for (int k = 0; k < d; ++k) {
      int piv = k;
      for (int r = k + 1; r < d; ++r) {
        if (std::abs(a[r][k]) > std::abs(a[piv][k])) piv = r;
      }
      for (int c = 0; c <= d; ++c) std::swap(a[k][c], a[piv][c]);
      for (int r = 0; r < d; ++r) {
        if (r == k) continue;
        const double f = a[r][k] / a[k][k];
        for (int c = k; c <= d; ++c) a[r][c] -= f * a[k][c];
      }
    }
    double sum = 0;
    const double eps = 1e-9;
    for (int k = 0; k < d; ++k) {
      const double lambda = a[k][d] / a[k][k];
      if (lambda < -eps) return false;
      sum += lambda;
    }
    return sum <= 1 + eps;
  };
  const Diamond root = *Diamond::FromCentre(d, grid_, Root());
  SimplexPoints s{};
  bool found = false;
  // Path order: the bisection below splits a path at its spine.
  root.ForEachPathSimplex([&](int, const Point&, const SimplexPoints& t) {
    if (!found && contains(t)) {
      s = t;
      found = true;
    }
  });
  if (!found) return Root();
  int cls = 0;
  for (;;) {
    const int k = d - cls;  // spine is (s[0], s[k])
    Point c{};
    for (int j = 0; j < d; ++j) c[j] = static_cast<uint32_t>((uint64_t{s[0][j]} + s[k][j]) / 2);
    if (!IsRefined(c)) return c;
    // Bisect at c: (s_0..s_{k-1}, c, m...) and (s_1..s_k, c, m...).
    SimplexPoints a{}, b{};
    for (int v = 0; v < k; ++v) {
      a[v] = s[v];
      b[v] = s[v + 1];
    }
    a[k] = b[k] = c;
    for (int v = k + 1; v <= d; ++v) a[v] = b[v] = s[v];
    s = contains(a) ? a : b;
    cls = (cls + 1) % d;
  }
}

}  // namespace diamesh
