// Hypercube addressing: dimensions, levels, integer points and Morton codes.
//
// A cube of level L and integer position p (0 <= p_k < 2^L) is the product of
// [p_k / 2^L, (p_k + 1) / 2^L] in the unit cube [0,1]^d. Its location code is
// the Morton interleaving of p: bit b of p_k goes to bit b*d + k.
//
// Vertices live on a grid of level K: a point with integer coordinates c
// (0 <= c_k <= 2^K) is c / 2^K. A triangulation of cubes of level <= L needs
// K = L + 1 (cube centres are half-integers at level L). A point is packed
// into one uint64 with 64/d bits per coordinate, which bounds K, and hence L:
//   MaxLevel(d) = 64/d - 2:  d=2: 30, d=3: 19, d=4: 14, d=5: 10, d=6: 8.
#ifndef DIAMESH_CORE_GRID_HYPERCUBE_H_
#define DIAMESH_CORE_GRID_HYPERCUBE_H_

#include <array>
#include <cstdint>

namespace diamesh {

inline constexpr int kMinDim = 2;
inline constexpr int kMaxDim = 6;

// Largest cube level supported in dimension d (see the file comment).
constexpr int MaxLevel(int d) { return 64 / d - 2; }
// Largest vertex grid level supported in dimension d.
constexpr int MaxGridLevel(int d) { return MaxLevel(d) + 1; }
// Bits per coordinate in a packed point key.
constexpr int PointKeyBits(int d) { return 64 / d; }

constexpr bool IsSupportedDim(int d) { return d >= kMinDim && d <= kMaxDim; }

// Integer coordinates; entries at index >= d are zero.
using Point = std::array<uint32_t, kMaxDim>;

// A cube of the nested mesh. Entries of pos at index >= d are zero.
struct Cube {
  int level = 0;
  Point pos{};
  friend bool operator==(const Cube&, const Cube&) = default;
};

// Morton location code of a position at a level (d*level <= 64 bits).
uint64_t MortonEncode(int d, int level, const Point& pos);
// Inverse of MortonEncode.
Point MortonDecode(int d, int level, uint64_t code);

// The Morton code of the cube's first descendant at level max_level: cubes
// sorted by (AnchorKey, level) are in depth-first (Morton) order, and a cube
// covers the key interval [AnchorKey, AnchorKey + 2^(d*(max_level-level))).
inline uint64_t AnchorKey(int d, int max_level, const Cube& c) {
  return MortonEncode(d, c.level, c.pos) << (d * (max_level - c.level));
}

// Packs a point with PointKeyBits(d) bits per coordinate (not interleaved).
inline uint64_t PackPoint(int d, const Point& p) {
  const int b = PointKeyBits(d);
  uint64_t key = 0;
  for (int k = d - 1; k >= 0; --k) key = (key << b) | p[k];
  return key;
}

inline Point UnpackPoint(int d, uint64_t key) {
  const int b = PointKeyBits(d);
  const uint64_t mask = (uint64_t{1} << b) - 1;
  Point p{};
  for (int k = 0; k < d; ++k) {
    p[k] = static_cast<uint32_t>(key & mask);
    key >>= b;
  }
  return p;
}

// Corner j (bit k of j selects the upper side in axis k) of a cube, on the
// vertex grid of level grid (grid >= c.level).
inline Point CubeCorner(int d, int grid, const Cube& c, unsigned j) {
  Point p{};
  const int shift = grid - c.level;
  for (int k = 0; k < d; ++k) p[k] = (c.pos[k] + ((j >> k) & 1u)) << shift;
  return p;
}

// n! for small n.
constexpr int64_t Factorial(int n) { return n <= 1 ? 1 : n * Factorial(n - 1); }

}  // namespace diamesh

#endif  // DIAMESH_CORE_GRID_HYPERCUBE_H_
