// A diamond record's presence mask (diamond_encoding.h): one bit per
// (parent, sector) pair, MaskBytes(d) bytes, bit b in byte b/8 at position
// b%8. The one copy of the mask's size and bit operations, for core's
// records (DiamondRecords::masks, MaskBytes(d) bytes per record) and for a
// single mask held by value (Mask).
#ifndef DIAMESH_CORE_ENCODING_MASK_H_
#define DIAMESH_CORE_ENCODING_MASK_H_

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>

#include "core/grid/hypercube.h"

namespace diamesh {

// max(d, (d-1) 2^(d-1)): 2, 8, 24, 64, 160 bits for d = 2..6.
constexpr int MaskBits(int d) { return std::max(d, (d - 1) << (d - 1)); }
constexpr int MaskBytes(int d) { return (MaskBits(d) + 7) / 8; }

// One mask by value, for any d <= kMaxDim; the bytes past MaskBytes(d) are 0.
inline constexpr int kMaxMaskBytes = MaskBytes(kMaxDim);
using Mask = std::array<uint8_t, kMaxMaskBytes>;

inline bool TestMaskBit(const uint8_t* mask, int bit) { return (mask[bit >> 3] >> (bit & 7)) & 1u; }
inline void SetMaskBit(uint8_t* mask, int bit) {
  mask[bit >> 3] |= static_cast<uint8_t>(1u << (bit & 7));
}
inline void ClearMaskBit(uint8_t* mask, int bit) {
  mask[bit >> 3] &= static_cast<uint8_t>(~(1u << (bit & 7)));
}
// The number of set bits in bytes mask[0, bytes).
inline int MaskOnes(const uint8_t* mask, int bytes) {
  int ones = 0;
  for (int b = 0; b < bytes; ++b) ones += std::popcount(mask[b]);
  return ones;
}
inline bool IsEmptyMask(const Mask& m) {
  return std::all_of(m.begin(), m.end(), [](uint8_t b) { return b == 0; });
}
// The Mask of the record mask at bytes (MaskBytes(d) of them).
inline Mask MaskFromBytes(int d, const uint8_t* bytes) {
  Mask m{};
  std::copy(bytes, bytes + MaskBytes(d), m.begin());
  return m;
}

}  // namespace diamesh

#endif  // DIAMESH_CORE_ENCODING_MASK_H_
