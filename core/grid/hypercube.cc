#include "core/grid/hypercube.h"

#include <array>

namespace diamesh {
namespace {

// Spread[d][b]: the 8 bits of b moved to bit positions 0, d, 2d, ..., 7d.
struct SpreadTables {
  std::array<std::array<uint64_t, 256>, kMaxDim + 1> spread{};
  SpreadTables() {
    for (int d = 1; d <= kMaxDim; ++d) {
      for (int b = 0; b < 256; ++b) {
        uint64_t v = 0;
        for (int i = 0; i < 8; ++i) v |= uint64_t{(b >> i) & 1u} << (i * d);
        spread[d][b] = v;
      }
    }
  }
};

const SpreadTables& Tables() {
  static const SpreadTables t;
  return t;
}

// Every second (third) bit of x, packed: the inverse of spreading a
// coordinate over a 2D (3D) Morton code.
uint64_t Compact1By1(uint64_t x) {
  x &= 0x5555555555555555ull;
  x = (x | (x >> 1)) & 0x3333333333333333ull;
  x = (x | (x >> 2)) & 0x0f0f0f0f0f0f0f0full;
  x = (x | (x >> 4)) & 0x00ff00ff00ff00ffull;
  x = (x | (x >> 8)) & 0x0000ffff0000ffffull;
  x = (x | (x >> 16)) & 0x00000000ffffffffull;
  return x;
}
uint64_t Compact1By2(uint64_t x) {
  x &= 0x1249249249249249ull;
  x = (x | (x >> 2)) & 0x10c30c30c30c30c3ull;
  x = (x | (x >> 4)) & 0x100f00f00f00f00full;
  x = (x | (x >> 8)) & 0x001f0000ff0000ffull;
  x = (x | (x >> 16)) & 0x001f00000000ffffull;
  x = (x | (x >> 32)) & 0x00000000001fffffull;
  return x;
}

// The inverses: x's bits spread to every second (third) bit.
uint64_t Spread1By1(uint64_t x) {
  x &= 0x00000000ffffffffull;
  x = (x | (x << 16)) & 0x0000ffff0000ffffull;
  x = (x | (x << 8)) & 0x00ff00ff00ff00ffull;
  x = (x | (x << 4)) & 0x0f0f0f0f0f0f0f0full;
  x = (x | (x << 2)) & 0x3333333333333333ull;
  x = (x | (x << 1)) & 0x5555555555555555ull;
  return x;
}
uint64_t Spread1By2(uint64_t x) {
  x &= 0x00000000001fffffull;
  x = (x | (x << 32)) & 0x001f00000000ffffull;
  x = (x | (x << 16)) & 0x001f0000ff0000ffull;
  x = (x | (x << 8)) & 0x100f00f00f00f00full;
  x = (x | (x << 4)) & 0x10c30c30c30c30c3ull;
  x = (x | (x << 2)) & 0x1249249249249249ull;
  return x;
}

}  // namespace

uint64_t MortonEncode(int d, int level, const Point& pos) {
  const uint32_t mask = level >= 32 ? ~uint32_t{0} : (uint32_t{1} << level) - 1;
  // Bit spreading for d = 2 and 3, the hot path of reading cubes and
  // balancing (d * level <= 64 keeps every bit).
  if (d == 2) return Spread1By1(pos[0] & mask) | Spread1By1(pos[1] & mask) << 1;
  if (d == 3) {
    return Spread1By2(pos[0] & mask) | Spread1By2(pos[1] & mask) << 1 |
           Spread1By2(pos[2] & mask) << 2;
  }
  // A byte of coordinate k at byte index j lands at bit 8*j*d + k.
  const auto& spread = Tables().spread[d];
  uint64_t code = 0;
  for (int k = 0; k < d; ++k) {
    uint32_t p = pos[k] & mask;
    for (int j = 0; p != 0 && 8 * j * d + k < 64; ++j, p >>= 8) {
      code |= spread[p & 0xffu] << (8 * j * d + k);
    }
  }
  return code;
}

Point MortonDecode(int d, int level, uint64_t code) {
  if (d * level < 64) code &= (uint64_t{1} << (d * level)) - 1;
  Point p{};
  // Bit compaction for d = 2 and 3, the hot path of reading records.
  if (d == 2) {
    p[0] = static_cast<uint32_t>(Compact1By1(code));
    p[1] = static_cast<uint32_t>(Compact1By1(code >> 1));
    return p;
  }
  if (d == 3) {
    for (int k = 0; k < 3; ++k) p[k] = static_cast<uint32_t>(Compact1By2(code >> k));
    return p;
  }
  for (int b = 0; b < level && code != 0; ++b) {  // high zero bits: done
    for (int k = 0; k < d; ++k) {
      p[k] |= static_cast<uint32_t>(code & 1u) << b;
      code >>= 1;
    }
  }
  return p;
}

}  // namespace diamesh
