// The bisection triangulation of one hypercube as a table, in dimension d.
//
// Local points of a cube are c + 2^s rho, rho in {-1,0,1}^d, where c is the
// cube's centre and 2^(s+1) its side; point index = sum_k (rho_k + 1) 3^k.
// A face of the cube is the local point at its centre (rho has a zero on
// each of the face's axes); the cube itself is the all-zero point.
//
// Tables are built once per d in the canonical orientation: a cube whose
// position is even on every axis. A cube with odd position on axis k is the
// mirror image on that axis (the spine rule in diamond.h depends only on
// that parity), so callers flip rho_k for those axes. Each mirror reverses
// orientation, so a cube with an odd number of odd axes takes its simplices
// from mirrored_points, where the spine's ends are swapped.
#ifndef DIAMESH_CORE_BISECTION_CUBE_TEMPLATE_H_
#define DIAMESH_CORE_BISECTION_CUBE_TEMPLATE_H_

#include <array>
#include <cstdint>
#include <vector>

#include "core/grid/hypercube.h"

namespace diamesh {

// A set of local points: 3^6 = 729 bits at most.
struct LocalSet {
  std::array<uint64_t, 12> w{};
  bool test(int i) const { return (w[i >> 6] >> (i & 63)) & 1u; }
  void set(int i) { w[i >> 6] |= uint64_t{1} << (i & 63); }
};

struct CubeTemplate {
  // A group of simplices that is present when face is not refined and
  // parent is refined (parent < 0: always, for the cube's own Kuhn
  // simplices). All simplices of a group belong to face's diamond (for
  // face == kNever, to a 0-diamond of a half-size cube).
  // A face index that is never refined: the groups of the half-size cubes
  // made by refining an edge.
  static constexpr int kNever = 729;
  struct Group {
    int face;
    int parent;
    int cls;          // class of face's diamond
    uint32_t first;   // index of the group's first simplex
    uint32_t count;
    // The diamond's cube level minus the cube's: 1 for the children of a
    // refined edge's diamond (half-size cubes' 0-diamonds), 0 otherwise.
    int finer = 0;
  };

  int dim = 0;
  int num_points = 0;   // 3^d
  int centre = 0;       // index of the cube centre
  int words = 0;        // 64-bit words used by a LocalSet
  std::vector<std::array<int8_t, kMaxDim>> rho;  // per local point
  std::vector<int> edges;                        // edge midpoints
  std::vector<LocalSet> faces_containing_edge;   // per entry of edges
  Group kuhn;                                    // the d! Kuhn simplices
  std::vector<Group> groups;                     // all other groups
  // (d+1) local point indices per simplex (3^6 > 255), positively oriented
  // in the canonical orientation.
  std::vector<uint16_t> points;
  // points with each simplex's spine ends (0 and d - cls) swapped: positive
  // in the mirror image on an odd number of axes.
  std::vector<uint16_t> mirrored_points;
  // The table for a cube at position pos: points or mirrored_points.
  const std::vector<uint16_t>& PointsFor(const Cube& cube) const {
    unsigned odd = 0;
    for (int k = 0; k < dim; ++k) odd += cube.pos[k] & 1u;
    return (odd & 1u) ? mirrored_points : points;
  }
  // Refining the face centred at a point of weight_masks[c] adds weights[c]
  // simplices ((d-k)! k! for a k-face), so a cube with refined set R has
  // d! + sum_c weights[c] |R & weight_masks[c]| simplices.
  std::vector<LocalSet> weight_masks;
  std::vector<int64_t> weights;
};

// The table for dimension d in [kMinDim, kMaxDim]; built on first use,
// thread-safe.
const CubeTemplate& CubeTemplateFor(int d);

// Packed keys (PackPoint) of a cube's local points: c + 2^s rho, mirrored on
// the axes where the cube's position is odd. Packed keys add field-wise
// without carries (every coordinate stays in [0, 2^grid]), so a local
// point's key is the centre's key plus a signed sum of per-axis steps.
struct CubeFrame {
  uint64_t centre_key;
  int64_t step[kMaxDim];  // +-(2^s << field offset), sign = mirror
  uint8_t level;
  uint64_t Key(const std::array<int8_t, kMaxDim>& rho, int d) const {
    uint64_t key = centre_key;
    for (int k = 0; k < d; ++k) key += static_cast<uint64_t>(rho[k] * step[k]);
    return key;
  }
};

// [in] grid > cube.level. [in] bits: bits per packed coordinate, >= grid + 1
// (PointKeyBits(d) gives PackPoint's layout).
inline CubeFrame CubeFrameOf(int d, int grid, const Cube& cube, int bits) {
  CubeFrame f;
  const int s = grid - cube.level - 1;
  Point centre{};
  for (int k = 0; k < d; ++k) {
    centre[k] = (2 * cube.pos[k] + 1) << s;
    const int64_t step = int64_t{1} << (s + bits * k);
    f.step[k] = (cube.pos[k] & 1u) ? -step : step;
  }
  uint64_t key = 0;
  for (int k = d - 1; k >= 0; --k) key = (key << bits) | centre[k];
  f.centre_key = key;
  f.level = static_cast<uint8_t>(cube.level);
  return f;
}

inline CubeFrame CubeFrameOf(int d, int grid, const Cube& cube) {
  return CubeFrameOf(d, grid, cube, PointKeyBits(d));
}

}  // namespace diamesh

#endif  // DIAMESH_CORE_BISECTION_CUBE_TEMPLATE_H_
