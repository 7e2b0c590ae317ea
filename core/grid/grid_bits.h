// A set of points of the vertex grid [0, 2^grid]^d stored as one bit per
// point, indexed with x fastest like a sampled field (grid_sampling.h). It
// costs (2^grid + 1)^d / 8 bytes whatever it holds, so it suits dense sets
// of grid points, where a hash set would miss the cache on every probe:
// the refined diamonds of a hierarchy refined by a field's error fill a
// good share of the field's own grid.
#ifndef DIAMESH_CORE_GRID_GRID_BITS_H_
#define DIAMESH_CORE_GRID_GRID_BITS_H_

#include <cstdint>
#include <vector>

#include "core/grid/hypercube.h"

namespace diamesh {

class GridBits {
 public:
  // (2^grid + 1)^d, saturated at 2^62 (no overflow for any supported grid).
  static uint64_t PointCount(int d, int grid) {
    const uint64_t side = (uint64_t{1} << grid) + 1;
    uint64_t n = 1;
    for (int k = 0; k < d; ++k) {
      if (n > (uint64_t{1} << 62) / side) return uint64_t{1} << 62;
      n *= side;
    }
    return n;
  }

  // The empty set. [in] d, grid: the caller bounds PointCount(d, grid) to
  // memory it can spend (PointCount / 8 bytes).
  GridBits(int d, int grid) : d_(d), side_((int64_t{1} << grid) + 1) {
    bits_.assign((PointCount(d, grid) + 63) / 64, 0);
  }

  // [in] p: a point of the grid (0 <= p_k <= 2^grid), not checked.
  bool Test(const Point& p) const {
    const uint64_t i = Index(p);
    return (bits_[i >> 6] >> (i & 63)) & 1u;
  }
  void Set(const Point& p) {
    const uint64_t i = Index(p);
    bits_[i >> 6] |= uint64_t{1} << (i & 63);
  }

 private:
  uint64_t Index(const Point& p) const {
    uint64_t i = 0;
    for (int k = d_ - 1; k >= 0; --k) i = i * static_cast<uint64_t>(side_) + p[k];
    return i;
  }
  int d_;
  int64_t side_;
  std::vector<uint64_t> bits_;
};

}  // namespace diamesh

#endif  // DIAMESH_CORE_GRID_GRID_BITS_H_
