#include "core/encoding/diamond_encoding.h"

#include <algorithm>
#include <array>
#include <bit>
#include <memory>
#include <mutex>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"
#include "core/util/huge_page_vector.h"
#include "core/util/key_numbering.h"
#include "core/util/radix_sort.h"
#include "core/util/recent_keys.h"

namespace diamesh {

uint64_t CentreKey(int d, const Point& centre) {
  return MortonEncode(d, PointKeyBits(d), centre);
}

Point CentreOfKey(int d, uint64_t key) {
  return MortonDecode(d, PointKeyBits(d), key);
}

int64_t SimplicesPerMaskBit(int d, int cls) {
  return cls == 0 ? Factorial(d - 1) : Factorial(d - cls) * Factorial(cls - 1);
}

namespace {

// The mask bit of a simplex of the diamond centred at c, from its vertices
// in the order of diamond.h, the spine's ends (vertices 0 and d - cls) in
// either order.
int MaskBitOfSimplex(int d, int cls, const Point& c, const SimplexPoints& s) {
  if (cls == 0) {
    // The first step of the path leaves the spine end c + 2^s tau, which
    // vertex 1 follows on one axis.
    uint32_t all = 0;
    for (int k = 0; k < d; ++k) all |= c[k];
    if (all == 0) return -1;  // the origin is no diamond's centre
    const int scale = std::countr_zero(all | (uint32_t{1} << 31));
    const int64_t h = int64_t{1} << scale;
    int axis = -1;
    for (int k = 0; k < d; ++k) {
      const int64_t top = ((c[k] >> (scale + 1)) & 1u) ? int64_t{c[k]} + h : int64_t{c[k]} - h;
      if (s[1][k] == top) continue;
      if (axis >= 0) return -1;
      axis = k;
    }
    return axis;
  }
  const Point& m1 = s[d - cls + 1];
  const Point& sector = s[d];
  int rank = 0, parent_rank = -1, side = 0;
  unsigned signs = 0;
  int sign_bit = 0;
  // First find the parent's axis, then pack the other even axes' signs.
  std::array<int, kMaxDim> even{};
  int ne = 0;
  for (int k = 0; k < d; ++k) {
    if (s[0][k] == s[d - cls][k]) even[ne++] = k;  // not a spine axis
  }
  if (ne != cls) return -1;
  for (rank = 0; rank < ne; ++rank) {
    const int k = even[rank];
    if (m1[k] != c[k]) {
      if (parent_rank >= 0) return -1;
      parent_rank = rank;
      side = m1[k] > c[k];
    }
  }
  if (parent_rank < 0) return -1;
  for (int r = 0; r < ne; ++r) {
    if (r == parent_rank) continue;
    const int k = even[r];
    if (sector[k] == c[k]) return -1;
    if (sector[k] > c[k]) signs |= 1u << sign_bit;
    ++sign_bit;
  }
  return ((2 * parent_rank + side) << (cls - 1)) | static_cast<int>(signs);
}

// Per dimension: the simplices of each mask bit for each set of odd axes,
// as offsets rho in {-1,0,1}^d from the centre in units of 2^s, for a
// diamond whose spine ends c + 2^s tau have tau = -1 on every odd axis.
// Other diamonds mirror the odd axes where tau = +1; an odd number of
// mirrors reverses orientation, so they take mirrored_rho, where every
// simplex has its spine's ends swapped.
struct DecodeTable {
  struct Group {
    uint32_t first;  // first vertex in rho
    uint32_t count;  // simplices
  };
  std::vector<std::vector<Group>> groups;        // [odd axes][bit]
  std::vector<std::array<int8_t, kMaxDim>> rho;  // (d+1) per simplex, positive
  std::vector<std::array<int8_t, kMaxDim>> mirrored_rho;
  // Morton key byte p with value v, as a packed point contribution.
  std::array<std::array<uint64_t, 256>, 8> morton_to_packed{};
};

std::unique_ptr<DecodeTable> BuildDecodeTable(int d) {
  auto t = std::make_unique<DecodeTable>();
  const int bits = PointKeyBits(d);
  for (int p = 0; p < 8; ++p) {
    for (int v = 0; v < 256; ++v) {
      uint64_t packed = 0;
      for (int b = 0; b < 8; ++b) {
        if (!((v >> b) & 1)) continue;
        const int g = 8 * p + b;
        const int axis = g % d, bit = g / d;
        if (g < d * bits) packed |= uint64_t{1} << (bit + bits * axis);
      }
      t->morton_to_packed[p][v] = packed;
    }
  }
  t->groups.resize(size_t{1} << d);
  for (unsigned odd = 1; odd < (1u << d); ++odd) {
    // Canonical centre on the grid of level 3: odd axes 1, even axes 2, so
    // s = 0, tau = -1, and every parent and sector is inside.
    Point c{};
    for (int k = 0; k < d; ++k) c[k] = ((odd >> k) & 1u) ? 1 : 2;
    const Diamond dm = *Diamond::FromCentre(d, 3, c);
    std::vector<std::vector<SimplexPoints>> by_bit(MaskBits(d));
    dm.ForEachSimplex([&](int, const Point&, const SimplexPoints& s) {
      by_bit[MaskBitOfSimplex(d, dm.cls(), c, s)].push_back(s);
    });
    auto& groups = t->groups[odd];
    for (const auto& simplices : by_bit) {
      DecodeTable::Group g{static_cast<uint32_t>(t->rho.size()),
                           static_cast<uint32_t>(simplices.size())};
      const int spine_end = d - dm.cls();
      for (const SimplexPoints& s : simplices) {
        auto offset = [&](int v) {
          std::array<int8_t, kMaxDim> r{};
          for (int k = 0; k < d; ++k) {
            r[k] = static_cast<int8_t>(static_cast<int>(s[v][k]) - static_cast<int>(c[k]));
          }
          return r;
        };
        for (int v = 0; v <= d; ++v) {
          t->rho.push_back(offset(v));
          t->mirrored_rho.push_back(offset(v == 0 ? spine_end : (v == spine_end ? 0 : v)));
        }
      }
      groups.push_back(g);
    }
  }
  return t;
}

const DecodeTable& DecodeTableFor(int d) {
  static std::once_flag once[kMaxDim + 1];
  static std::unique_ptr<DecodeTable> table[kMaxDim + 1];
  std::call_once(once[d], [d] { table[d] = BuildDecodeTable(d); });
  return *table[d];
}


// The geometry of a record's diamond, from its key alone.
struct RecordFrame {
  uint64_t centre;         // packed point
  unsigned odd;            // odd axes
  int cls;
  int scale;                // trailing zero bits of the centre's coordinates
  bool mirrored;            // an odd number of mirrored axes
  int64_t off[kMaxDim][3];  // packed offset of rho_k = -1, 0, +1
};

RecordFrame FrameOfKey(int d, const DecodeTable& t, uint64_t key) {
  RecordFrame f;
  uint64_t packed = 0;
  for (int p = 0; p < 8; ++p) packed += t.morton_to_packed[p][(key >> (8 * p)) & 0xff];
  f.centre = packed;
  const int bits = PointKeyBits(d);
  const uint64_t field = (uint64_t{1} << bits) - 1;
  uint32_t coord[kMaxDim];
  uint32_t all = 0;
  for (int k = 0; k < d; ++k) {
    coord[k] = static_cast<uint32_t>((packed >> (bits * k)) & field);
    all |= coord[k];
  }
  const int s = std::countr_zero(all | (uint32_t{1} << 31));
  f.odd = 0;
  unsigned mirrors = 0;
  for (int k = 0; k < d; ++k) {
    const int64_t step = int64_t{1} << (s + bits * k);
    const bool odd = (coord[k] >> s) & 1u;
    const bool mirror = odd && ((coord[k] >> (s + 1)) & 1u);  // tau = +1
    f.odd |= static_cast<unsigned>(odd) << k;
    mirrors += mirror;
    f.off[k][0] = mirror ? step : -step;
    f.off[k][1] = 0;
    f.off[k][2] = mirror ? -step : step;
  }
  f.cls = d - std::popcount(f.odd);
  f.scale = s;
  f.mirrored = (mirrors & 1u) != 0;
  return f;
}

}  // namespace

int MaskBitOf(int d, int cls, const Point& centre, const SimplexPoints& s) {
  return MaskBitOfSimplex(d, cls, centre, s);
}

absl::StatusOr<DiamondRecords> EncodeSimplices(const SimplexMesh& mesh) {
  const int d = mesh.dim;
  if (mesh.diamond_class.size() != mesh.num_simplices()) {
    return absl::InvalidArgumentError("the mesh has no diamond classes");
  }
  const int mask_bytes = MaskBytes(d);
  // A diamond's simplices come from neighbouring cubes, close together in
  // the mesh's order: a small direct-mapped cache gathers most of each
  // diamond's parts, and only what it evicts (a fraction of the diamonds,
  // some in pieces) is sorted and merged. A hash map over all diamonds
  // missed the cache on every simplex: 60% of the time at 2x10^7.
  struct Partial {
    uint64_t key = ~uint64_t{0};
    uint32_t count = 0;
    uint8_t cls = 0;
    Mask mask{};
  };
  RecentKeys<Partial> cache;
  cache.Reset(mesh.num_simplices(), Partial{});
  std::vector<Partial> evicted;
  for (size_t t = 0; t < mesh.num_simplices(); ++t) {
    const int cls = mesh.diamond_class[t];
    SimplexPoints s{};
    for (int v = 0; v <= d; ++v) s[v] = mesh.vertex(mesh.simplex(t)[v]);
    Point c{};
    bool even_sum = cls < d;
    for (int k = 0; k < d && even_sum; ++k) {
      const uint64_t sum = uint64_t{s[0][k]} + s[d - cls][k];  // 2^32 in 2D
      even_sum = sum % 2 == 0;
      c[k] = static_cast<uint32_t>(sum / 2);
    }
    const int bit = even_sum ? MaskBitOfSimplex(d, cls, c, s) : -1;
    const uint64_t key = CentreKey(d, c);
    Partial& slot = cache.Slot(key);
    if (slot.key != key) {
      if (slot.key != ~uint64_t{0}) evicted.push_back(slot);
      slot = Partial{key, 0, static_cast<uint8_t>(cls), {}};
    }
    if (bit < 0 || slot.cls != cls) {
      return absl::InvalidArgumentError(absl::StrCat(
          "simplex ", t, " is not an RSB simplex of a class-", cls, " diamond"));
    }
    SetMaskBit(slot.mask.data(), bit);
    ++slot.count;
  }
  // What the cache still holds.
  cache.ForEach([&](const Partial& p) {
    if (p.key != ~uint64_t{0}) evicted.push_back(p);
  });
  // Parts of one diamond are adjacent once sorted by key (a radix sort).
  if (evicted.size() >= (size_t{1} << 32)) {
    return absl::ResourceExhaustedError("the mesh has 2^32 diamond parts or more");
  }
  std::vector<uint32_t> order;
  order.reserve(evicted.size());
  {
    std::vector<KeyValue> items(evicted.size()), scratch(evicted.size());
    for (uint32_t i = 0; i < items.size(); ++i) items[i] = {evicted[i].key, i};
    RadixSortInRuns(items.data(), scratch.data(), items.size(), d * PointKeyBits(d),
                    [&](const KeyValue* run, size_t m) {
                      for (size_t r = 0; r < m; ++r) order.push_back(run[r].value);
                    });
  }
  DiamondRecords out;
  out.dim = d;
  out.grid = mesh.grid;
  out.keys.reserve(order.size());
  out.masks.reserve(order.size() * mask_bytes);
  for (size_t r = 0; r < order.size();) {
    Partial whole = evicted[order[r]];
    for (++r; r < order.size() && evicted[order[r]].key == whole.key; ++r) {
      const Partial& p = evicted[order[r]];
      if (p.cls != whole.cls) {
        return absl::InvalidArgumentError(absl::StrCat(
            "the diamond at key ", whole.key, " has simplices of classes ", int{whole.cls},
            " and ", int{p.cls}));
      }
      // A part's simplices may arrive in several pieces: the masks are
      // joined, and the count below checks that the parts are whole.
      whole.count += p.count;
      for (int b = 0; b < mask_bytes; ++b) whole.mask[b] |= p.mask[b];
    }
    const auto dm = Diamond::FromCentre(d, mesh.grid, CentreOfKey(d, whole.key));
    if (!dm || dm->cls() != whole.cls) {
      return absl::InvalidArgumentError(absl::StrCat(
          "the simplices at key ", whole.key, " are not RSB simplices of a class-",
          int{whole.cls}, " diamond"));
    }
    // Each simplex names one part, and a part has per_bit distinct
    // simplices, so (without duplicates) the parts are whole iff the count
    // is per_bit times the number of parts.
    const int parts = MaskOnes(whole.mask.data(), mask_bytes);
    const int64_t per_bit = SimplicesPerMaskBit(d, whole.cls);
    if (whole.count != parts * per_bit) {
      return absl::InvalidArgumentError(absl::StrCat(
          "the diamond at key ", whole.key, " holds ", whole.count, " simplices in ", parts,
          " parts of ", per_bit,
          ": the mesh is not a union of diamond parts"));
    }
    out.keys.push_back(whole.key);
    out.masks.insert(out.masks.end(), whole.mask.begin(), whole.mask.begin() + mask_bytes);
  }
  return out;
}

absl::Status CheckRecordShape(int d, int grid, uint64_t centre_key, const uint8_t* mask) {
  const int mask_bytes = MaskBytes(d);
  bool any = false;
  for (int b = 0; b < mask_bytes; ++b) any = any || mask[b] != 0;
  const int bits = MaskBits(d);
  if (bits % 8 != 0 && (mask[mask_bytes - 1] >> (bits % 8)) != 0) any = false;
  if (!any) return absl::InvalidArgumentError(absl::StrCat("diamond record ", centre_key, ": bad mask"));
  // The key is a diamond centre of the grid: no bits past d * PointKeyBits,
  // every coordinate <= 2^grid, and not a corner of the domain (every
  // coordinate 0 or 2^grid), which is all Diamond::FromCentre asks.
  const int total_bits = d * PointKeyBits(d);
  bool centre_ok = total_bits >= 64 || (centre_key >> total_bits) == 0;
  if (centre_ok) {
    const Point c = CentreOfKey(d, centre_key);
    const uint32_t top = uint32_t{1} << grid;
    bool corner = true;
    for (int k = 0; k < d; ++k) {
      centre_ok = centre_ok && c[k] <= top;
      corner = corner && (c[k] == 0 || c[k] == top);
    }
    centre_ok = centre_ok && !corner;
  }
  if (!centre_ok) {
    return absl::InvalidArgumentError(
        absl::StrCat("diamond record ", centre_key, ": not a diamond centre"));
  }
  return absl::OkStatus();
}

absl::Status ValidateRecords(const DiamondRecords& records) {
  const int d = records.dim;
  if (!IsSupportedDim(d)) {
    return absl::InvalidArgumentError(absl::StrCat("dim ", d, " is not supported"));
  }
  if (records.grid < 1 || records.grid > MaxGridLevel(d)) {
    return absl::InvalidArgumentError(
        absl::StrCat("grid level ", records.grid, " is outside [1, ", MaxGridLevel(d), "]"));
  }
  const int mask_bytes = MaskBytes(d);
  if (records.masks.size() != records.keys.size() * mask_bytes) {
    return absl::InvalidArgumentError("mask array size does not match the record count");
  }
  for (size_t r = 0; r < records.size(); ++r) {
    if (r > 0 && records.keys[r] <= records.keys[r - 1]) {
      return absl::InvalidArgumentError(
          absl::StrCat("record ", r, ": keys are not strictly increasing"));
    }
    const auto dm = Diamond::FromCentre(d, records.grid, CentreOfKey(d, records.keys[r]));
    if (!dm || CentreKey(d, dm->centre()) != records.keys[r]) {
      return absl::InvalidArgumentError(absl::StrCat(
          "record ", r, ": key ", records.keys[r], " is not a diamond centre of the grid"));
    }
    // The bits a diamond of this class can have inside the domain.
    std::vector<bool> allowed(MaskBits(d), false);
    dm->ForEachSimplex([&](int, const Point&, const SimplexPoints& s) {
      allowed[MaskBitOfSimplex(d, dm->cls(), dm->centre(), s)] = true;
    });
    bool any = false;
    for (int b = 0; b < mask_bytes * 8; ++b) {
      if (!TestMaskBit(records.mask(r), b)) continue;
      if (b >= MaskBits(d) || !allowed[b]) {
        return absl::InvalidArgumentError(absl::StrCat(
            "record ", r, ": mask bit ", b, " names no part of a class-", dm->cls(),
            " diamond inside the domain"));
      }
      any = true;
    }
    if (!any) {
      return absl::InvalidArgumentError(absl::StrCat("record ", r, ": empty mask"));
    }
  }
  return absl::OkStatus();
}

int64_t CountSimplices(const DiamondRecords& records, size_t begin, size_t end) {
  const int d = records.dim;
  const int mask_bytes = MaskBytes(d);
  const DecodeTable& t = DecodeTableFor(d);
  int64_t total = 0;
  for (size_t r = begin; r < end; ++r) {
    const RecordFrame f = FrameOfKey(d, t, records.keys[r]);
    total += MaskOnes(records.mask(r), mask_bytes) * SimplicesPerMaskBit(d, f.cls);
  }
  return total;
}

int MaxSimplicesPerRecord(int d) {
  int64_t m = 0;
  for (int i = 0; i < d; ++i) m = std::max(m, Diamond::SimplexCount(d, i));
  return static_cast<int>(m);
}

namespace {

// The decoding loop with the dimension fixed at compile time, so the key
// sums unroll.
template <int D>
size_t DecodeChunkD(const DiamondRecords& records, size_t& next, size_t end,
                    uint64_t* out, size_t capacity, uint8_t* classes, uint8_t* levels) {
  constexpr int kWidth = D + 1;
  const int mask_bytes = MaskBytes(D);
  const DecodeTable& t = DecodeTableFor(D);
  int64_t per_bit[D];
  for (int i = 0; i < D; ++i) per_bit[i] = SimplicesPerMaskBit(D, i);
  const int level_above = records.grid - 1;  // cube level = grid - scale - 1
  size_t written = 0;
  size_t r = next;
  for (; r < end; ++r) {
    const RecordFrame f = FrameOfKey(D, t, records.keys[r]);
    const auto& groups = t.groups[f.odd];
    const std::array<int8_t, kMaxDim>* const rho_table =
        f.mirrored ? t.mirrored_rho.data() : t.rho.data();
    const uint8_t* mask = &records.masks[r * mask_bytes];
    const int ones = MaskOnes(mask, mask_bytes);
    if (written + ones * per_bit[f.cls] > capacity) break;
    for (int byte = 0; byte < mask_bytes; ++byte) {
      for (unsigned m = mask[byte]; m != 0; m &= m - 1) {
        const DecodeTable::Group& g = groups[byte * 8 + std::countr_zero(m)];
        const std::array<int8_t, kMaxDim>* rho = rho_table + g.first;
        uint64_t* dst = out + written * kWidth;
        for (uint32_t n = 0; n < g.count * kWidth; ++n, ++rho) {
          uint64_t key = f.centre;
          for (int k = 0; k < D; ++k) key += static_cast<uint64_t>(f.off[k][(*rho)[k] + 1]);
          dst[n] = key;
        }
        if (classes) std::fill_n(classes + written, g.count, static_cast<uint8_t>(f.cls));
        if (levels) std::fill_n(levels + written, g.count, static_cast<uint8_t>(level_above - f.scale));
        written += g.count;
      }
    }
  }
  next = r;
  return written;
}

}  // namespace

size_t DecodeChunk(const DiamondRecords& records, size_t& next, size_t end, uint64_t* out,
                   size_t capacity, uint8_t* classes, uint8_t* levels) {
  switch (records.dim) {
    case 2: return DecodeChunkD<2>(records, next, end, out, capacity, classes, levels);
    case 3: return DecodeChunkD<3>(records, next, end, out, capacity, classes, levels);
    case 4: return DecodeChunkD<4>(records, next, end, out, capacity, classes, levels);
    case 5: return DecodeChunkD<5>(records, next, end, out, capacity, classes, levels);
    case 6: return DecodeChunkD<6>(records, next, end, out, capacity, classes, levels);
  }
  return 0;
}

void DecodeRecords(const DiamondRecords& records, size_t begin, size_t end,
                   std::vector<uint64_t>& expanded, SimplexLabels* labels) {
  const int width = records.dim + 1;
  const size_t total = static_cast<size_t>(CountSimplices(records, begin, end));
  const size_t at = expanded.size() / width;
  ReserveOnHugePages(expanded, (at + total) * width);
  expanded.resize((at + total) * width);
  if (labels) {
    labels->diamond_class.resize(at + total);
    labels->level.resize(at + total);
  }
  size_t next = begin;
  DecodeChunk(records, next, end, expanded.data() + at * width, total,
              labels ? labels->diamond_class.data() + at : nullptr,
              labels ? labels->level.data() + at : nullptr);
}

std::pair<size_t, size_t> KeyRange(const DiamondRecords& records, uint64_t lo, uint64_t hi) {
  const auto b = std::lower_bound(records.keys.begin(), records.keys.end(), lo);
  const auto e = std::lower_bound(b, records.keys.end(), hi);
  return {static_cast<size_t>(b - records.keys.begin()),
          static_cast<size_t>(e - records.keys.begin())};
}

// Numbering by sorting, as Triangulate does: a hash map of every point
// misses the cache on most probes once the mesh outgrows it. A simplex
// shares most points with the ones just before it, so a small cache of
// recent keys drops most repeats: a repeat stores its first slot, flagged;
// the sort merges the rest. From slot 2^31 on, slots no longer fit beside
// the flag: those points all go to the sort.
ExpandedIndexer::ExpandedIndexer(int d, int grid, size_t expected_points) : d_(d), grid_(grid) {
  ids_.reserve(expected_points);
  items_.reserve(expected_points / 4 + 1024);
  recent_.Reset(expected_points ? expected_points / (d + 1) : size_t{1} << 16,
                KeyValue{~uint64_t{0}, 0});
}

void ExpandedIndexer::Add(uint64_t key) {
  const size_t slot = ids_.size();
  ids_.push_back(0);
  if (slot < kAliasFlag &&
      AliasRecentRepeat(recent_, key, static_cast<uint32_t>(slot), ids_.back())) {
    return;
  }
  items_.push_back({key, static_cast<uint32_t>(slot)});
}

absl::StatusOr<SimplexMesh> ExpandedIndexer::Finish() && {
  const size_t n = ids_.size();
  if (n >= (size_t{1} << 32)) {
    return absl::ResourceExhaustedError(
        absl::StrCat(n, " simplex points: an indexed mesh holds fewer than 2^32"));
  }
  SimplexMesh mesh;
  mesh.dim = d_;
  mesh.grid = grid_;
  std::vector<KeyValue> scratch(items_.size());
  std::vector<uint64_t> vertices;
  NumberDistinctKeys(items_.data(), scratch.data(), items_.size(), d_ * PointKeyBits(d_),
                     ids_.data(), vertices);
  std::vector<KeyValue>().swap(scratch);
  std::vector<KeyValue>().swap(items_);
  if (vertices.size() >= kAliasFlag) {  // ids would look like aliases
    return absl::ResourceExhaustedError(
        absl::StrCat(vertices.size(), " distinct vertices: an indexed mesh holds fewer than 2^31"));
  }
  const size_t aliased = std::min(n, size_t{kAliasFlag});
  for (size_t i = 0; i < aliased; ++i) ids_[i] = ResolveAlias(ids_.data(), ids_[i]);
  mesh.simplices = std::move(ids_);
  mesh.coords.resize(vertices.size() * d_);
  for (size_t v = 0; v < vertices.size(); ++v) {
    const Point p = UnpackPoint(d_, vertices[v]);
    for (int k = 0; k < d_; ++k) mesh.coords[v * d_ + k] = p[k];
  }
  return mesh;
}

SimplexMesh IndexExpanded(int d, int grid, const std::vector<uint64_t>& expanded,
                          const SimplexLabels* labels) {
  ExpandedIndexer indexer(d, grid, expanded.size());
  for (uint64_t key : expanded) indexer.Add(key);
  SimplexMesh mesh = *std::move(indexer).Finish();  // within the contract's limits
  if (labels) {
    mesh.diamond_class = labels->diamond_class;
    mesh.level = labels->level;
  }
  return mesh;
}

SimplexMesh DecodeToMesh(const DiamondRecords& records) {
  std::vector<uint64_t> expanded;
  SimplexLabels labels;
  DecodeRecords(records, 0, records.size(), expanded, &labels);
  return IndexExpanded(records.dim, records.grid, expanded, &labels);
}

}  // namespace diamesh
