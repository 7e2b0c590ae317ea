#include "store/storage_keys.h"

#include <algorithm>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "core/bisection/diamond.h"
#include "core/encoding/diamond_encoding.h"
#include "core/util/coding.h"

namespace diamesh::server {
namespace {

absl::Status Loss(std::string_view what) {
  return absl::DataLossError(absl::StrCat("corrupt record: ", std::string(what)));
}

// The mesh id, then a 64-bit Morton key, both big-endian: the key of a cube
// page or a diamond page.
std::string MortonKeyOf(uint32_t id, uint64_t key) {
  std::string s;
  s.reserve(12);
  PutFixedBE<uint32_t>(s, id);
  PutFixedBE<uint64_t>(s, key);
  return s;
}

}  // namespace

std::string MeshPrefix(uint32_t id) {
  std::string s;
  PutFixedBE<uint32_t>(s, id);
  return s;
}

std::string MeshEnd(uint32_t id) {
  if (id == UINT32_MAX) return std::string(5, '\xff');  // past every 4-byte prefix key
  return MeshPrefix(id + 1);
}

// --- meshes ---

std::string EncodeMeshValue(uint32_t id, const diamesh::v1::Mesh& mesh) {
  std::string s;
  s.push_back(static_cast<char>(kFormatV1));
  PutFixedBE<uint32_t>(s, id);
  mesh.AppendToString(&s);
  return s;
}

absl::Status DecodeMeshValue(std::string_view name, std::string_view value, uint32_t* id,
                             diamesh::v1::Mesh* mesh) {
  if (value.size() < 5 || static_cast<uint8_t>(value[0]) != kFormatV1) {
    return Loss(absl::StrCat("mesh descriptor '", std::string(name), "': bad format or size"));
  }
  *id = GetFixedBE<uint32_t>(value.data() + 1);
  if (!mesh->ParseFromArray(value.data() + 5, static_cast<int>(value.size() - 5)) ||
      mesh->name() != name) {
    return Loss(absl::StrCat("mesh descriptor '", std::string(name), "' does not parse"));
  }
  return absl::OkStatus();
}

// --- cubes ---

std::string CubePageKey(uint32_t id, uint64_t page) { return MortonKeyOf(id, page); }

std::string LegacyCubeKey(uint32_t id, uint64_t anchor, int level) {
  std::string s;
  s.reserve(kLegacyCubeKeySize);
  PutFixedBE<uint32_t>(s, id);
  PutFixedBE<uint64_t>(s, anchor);
  s.push_back(static_cast<char>(level));
  return s;
}

absl::Status DecodeLegacyCubeKey(std::string_view key, int d, int max_level, Cube* cube) {
  if (key.size() != kLegacyCubeKeySize) return Loss("cube key size");
  const uint64_t anchor = GetFixedBE<uint64_t>(key.data() + 4);
  const int level = static_cast<uint8_t>(key[12]);
  if (level > max_level) return Loss(absl::StrCat("cube level ", level, " > ", max_level));
  const int shift = d * (max_level - level);
  if (shift < 64 && (anchor & ((uint64_t{1} << shift) - 1)) != 0) {
    return Loss("cube anchor not aligned to its level");
  }
  if (d * max_level < 64 && (anchor >> (d * max_level)) != 0) return Loss("cube anchor range");
  cube->level = level;
  cube->pos = MortonDecode(d, level, shift >= 64 ? 0 : anchor >> shift);
  return absl::OkStatus();
}

std::string LegacyCubeValue() { return std::string(1, static_cast<char>(kFormatV1)); }

absl::Status CheckLegacyCubeValue(std::string_view value) {
  if (value.size() != 1 || static_cast<uint8_t>(value[0]) != kFormatV1) {
    return Loss("cube value format");
  }
  return absl::OkStatus();
}

// --- diamonds ---

std::string DiamondKey(uint32_t id, uint64_t centre_key) { return MortonKeyOf(id, centre_key); }

std::string DiamondPageValue(int d, const uint64_t* keys, const uint8_t* masks, size_t n) {
  const int mb = MaskBytes(d);
  std::string s;
  s.reserve(1 + 10 + n * (2 + mb));
  s.push_back(static_cast<char>(kDiamondPageFormat));
  PutVarint64(s, n);
  uint64_t prev = n ? DiamondPageOf(d, keys[0]) : 0;
  for (size_t i = 0; i < n; ++i) {
    PutVarint64(s, keys[i] - prev);
    prev = keys[i];
  }
  s.append(reinterpret_cast<const char*>(masks), n * mb);
  return s;
}

absl::Status DecodeDiamondPage(int d, int grid, uint64_t page, std::string_view value,
                               std::vector<uint64_t>& keys, std::vector<uint8_t>& masks) {
  auto bad = [&](std::string_view why) {
    return Loss(absl::StrCat("diamond page ", page, ": ", std::string(why)));
  };
  const uint64_t span = uint64_t{1} << DiamondPageShift(d);
  if (DiamondPageOf(d, page) != page) return bad("key not aligned");
  const auto* p = reinterpret_cast<const uint8_t*>(value.data());
  const uint8_t* end = p + value.size();
  if (p == end || *p++ != kDiamondPageFormat) return bad("bad format");
  uint64_t n = 0;
  if (GetVarint64(p, end, n) != VarintResult::kOk || n == 0 || n > span) return bad("bad record count");
  const int mb = MaskBytes(d);
  const size_t first = keys.size();
  uint64_t key = page;
  for (uint64_t i = 0; i < n; ++i) {
    uint64_t step = 0;
    if (GetVarint64(p, end, step) != VarintResult::kOk) return bad("truncated keys");
    // Each step stays in the page, and only the first may be 0.
    if ((i > 0 && step == 0) || step >= span || key - page + step >= span) {
      return bad("keys out of order or outside the page");
    }
    key += step;
    keys.push_back(key);
  }
  if (static_cast<size_t>(end - p) != n * mb) return bad("bad size");
  const size_t at = masks.size();
  masks.insert(masks.end(), p, end);
  for (uint64_t i = 0; i < n; ++i) {
    if (absl::Status st = CheckDiamondMask(d, grid, keys[first + i], masks.data() + at + i * mb);
        !st.ok()) {
      return st;
    }
  }
  return absl::OkStatus();
}

absl::Status CheckDiamondMask(int d, int grid, uint64_t centre_key, const uint8_t* mask) {
  if (absl::Status st = CheckRecordShape(d, grid, centre_key, mask); !st.ok()) {
    return Loss(std::string(st.message()));
  }
  return absl::OkStatus();
}

// --- fields ---

std::string FieldKey(uint32_t id, uint32_t chunk) {
  std::string s;
  PutFixedBE<uint32_t>(s, id);
  PutFixedBE<uint32_t>(s, chunk);
  return s;
}

std::string FieldValue(const float* samples, size_t n) {
  std::string s;
  s.reserve(1 + 4 * n + 4);
  s.push_back(static_cast<char>(kFormatV1));
  for (size_t i = 0; i < n; ++i) {
    uint32_t bits;
    std::memcpy(&bits, &samples[i], 4);
    PutFixedLE<uint32_t>(s, bits);
  }
  PutFixedLE<uint32_t>(s, Crc32(s));
  return s;
}

absl::Status DecodeFieldValue(std::string_view value, size_t expected, std::vector<float>& out) {
  if (value.size() != 1 + 4 * expected + 4 || static_cast<uint8_t>(value[0]) != kFormatV1) {
    return Loss("field chunk: bad format or size");
  }
  const size_t body = value.size() - 4;
  if (Crc32(value.substr(0, body)) != GetFixedLE<uint32_t>(value.data() + body)) {
    return Loss("field chunk: CRC mismatch");
  }
  const size_t at = out.size();
  out.resize(at + expected);
  for (size_t i = 0; i < expected; ++i) {
    const uint32_t bits = GetFixedLE<uint32_t>(value.data() + 1 + 4 * i);
    std::memcpy(&out[at + i], &bits, 4);
  }
  return absl::OkStatus();
}

// --- simplices ---

std::string SimplexKey(uint32_t id, uint64_t centre_key, int bit, int ordinal) {
  std::string s;
  s.reserve(kSimplexKeySize);
  PutFixedBE<uint32_t>(s, id);
  PutFixedBE<uint64_t>(s, centre_key);
  s.push_back(static_cast<char>(bit));
  s.push_back(static_cast<char>(ordinal));
  return s;
}

std::string SimplexValue(int d, const uint64_t* packed) {
  std::string s;
  s.reserve(1 + 8 * (d + 1));
  s.push_back(static_cast<char>(kFormatV1));
  for (int v = 0; v <= d; ++v) PutFixedLE<uint64_t>(s, packed[v]);
  return s;
}

absl::Status DecodeSimplexValue(int d, std::string_view value, uint64_t* packed) {
  if (value.size() != static_cast<size_t>(1 + 8 * (d + 1)) ||
      static_cast<uint8_t>(value[0]) != kFormatV1) {
    return Loss("explicit simplex: bad format or size");
  }
  for (int v = 0; v <= d; ++v) packed[v] = GetFixedLE<uint64_t>(value.data() + 1 + 8 * v);
  return absl::OkStatus();
}

// --- box queries ---

std::vector<std::pair<uint64_t, uint64_t>> MortonRangesForBox(int d, const Point& lo,
                                                              const Point& hi,
                                                              size_t max_ranges) {
  const int bits = PointKeyBits(d);
  struct Block {
    int t;          // depth: the block has side 2^(bits - t)
    uint64_t code;  // Morton code of its position at depth t
    Point pos;
  };
  using u128 = unsigned __int128;
  auto range_of = [&](const Block& b) {
    const int shift = d * (bits - b.t);
    const u128 first = static_cast<u128>(b.code) << shift;
    const u128 last = first + ((static_cast<u128>(1) << shift) - 1);
    return std::make_pair(static_cast<uint64_t>(first), static_cast<uint64_t>(last));
  };
  // 0: disjoint, 1: straddles, 2: inside.
  auto classify = [&](const Block& b) {
    bool inside = true;
    for (int k = 0; k < d; ++k) {
      const int side = bits - b.t;
      const uint64_t a = uint64_t{b.pos[k]} << side;
      const uint64_t z = a + ((uint64_t{1} << side) - 1);
      if (z < lo[k] || a > hi[k]) return 0;
      if (a < lo[k] || z > hi[k]) inside = false;
    }
    return inside ? 2 : 1;
  };
  std::vector<std::pair<uint64_t, uint64_t>> out;
  for (int k = 0; k < d; ++k) {
    if (lo[k] > hi[k]) return out;
  }
  std::vector<Block> partial;
  {
    const Block root{0, 0, Point{}};
    const int c = classify(root);
    if (c == 0) return out;
    if (c == 2) {
      out.push_back(range_of(root));
      return out;
    }
    partial.push_back(root);
  }
  std::vector<Block> next;
  std::vector<Block> full;
  while (!partial.empty() && partial.front().t < bits) {
    next.clear();
    std::vector<Block> new_full;
    for (const Block& b : partial) {
      for (unsigned j = 0; j < (1u << d); ++j) {
        Block c{b.t + 1, (b.code << d) | j, {}};
        for (int k = 0; k < d; ++k) c.pos[k] = (b.pos[k] << 1) | ((j >> k) & 1u);
        const int cl = classify(c);
        if (cl == 2) new_full.push_back(c);
        if (cl == 1) next.push_back(c);
      }
    }
    if (full.size() + new_full.size() + next.size() > max_ranges) break;
    full.insert(full.end(), new_full.begin(), new_full.end());
    partial.swap(next);
  }
  for (const Block& b : full) out.push_back(range_of(b));
  for (const Block& b : partial) out.push_back(range_of(b));
  std::sort(out.begin(), out.end());
  std::vector<std::pair<uint64_t, uint64_t>> merged;
  for (const auto& r : out) {
    if (!merged.empty() && merged.back().second != UINT64_MAX &&
        merged.back().second + 1 >= r.first) {
      merged.back().second = std::max(merged.back().second, r.second);
    } else {
      merged.push_back(r);
    }
  }
  return merged;
}

}  // namespace diamesh::server
