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

}  // namespace

uint64_t MortonEncode(int d, int level, const Point& pos) {
  // A byte of coordinate k at byte index j lands at bit 8*j*d + k.
  const auto& spread = Tables().spread[d];
  uint64_t code = 0;
  for (int k = 0; k < d; ++k) {
    uint32_t p = pos[k] & (level >= 32 ? ~uint32_t{0} : (uint32_t{1} << level) - 1);
    for (int j = 0; p != 0 && 8 * j * d + k < 64; ++j, p >>= 8) {
      code |= spread[p & 0xffu] << (8 * j * d + k);
    }
  }
  return code;
}

Point MortonDecode(int d, int level, uint64_t code) {
  Point p{};
  for (int b = 0; b < level && code != 0; ++b) {  // high zero bits: done
    for (int k = 0; k < d; ++k) {
      p[k] |= static_cast<uint32_t>(code & 1u) << b;
      code >>= 1;
    }
  }
  return p;
}

}  // namespace diamesh
