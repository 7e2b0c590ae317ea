// Exact cuts of a simplicial mesh by axis-aligned hyperplanes x_k = c: a
// d-dimensional mesh cut by m of them is a (d-m)-dimensional simplicial
// mesh, so that a 4D (x, y, z, t) mesh is viewed as 3D frames in time.
//
// The cut of a d-simplex S by x_k = c, with the vertices below the plane A
// (x_k < c) and above it B, is the convex polytope whose vertices are the
// points where the edges (a, b) of A x B cross: combinatorially the product
// of two simplices, Delta^(|A|-1) x Delta^(|B|-1). It is split into
// (d-1)-simplices by the staircase rule: with A and B each sorted by vertex
// index, every monotone lattice path from (A_0, B_0) to (A_last, B_last)
// gives the simplex of the crossing points along it. The rule restricts to
// the staircase split of every face, so neighbouring simplices, which share
// a facet and thus its vertices, split their common face alike: the cut of
// a conforming mesh is conforming.
//
// Exactness. Coordinates are exact rationals (128-bit numerators and a
// common denominator per point), so every side test is exact. A vertex on
// the plane counts as below (a symbolic perturbation, c + epsilon). A facet
// lying in the plane is then the section of the cell above it; where no
// cell is above it (the mesh's boundary, global or local, as for a box
// extracted from a mesh), it is taken from the cell below instead, so it
// is cut exactly once and never missed. The perturbation can make two
// crossing points coincide (at a vertex on the plane); cells with a
// repeated point are dropped.
//
// Orientation, without a determinant. Write the crossing point of (a, b) in
// barycentric coordinates of S scaled positive: h_b at a, -h_a at b, with
// h = x_k - c. With q = B_0 appended, eliminating along the staircase path
// leaves one positive entry per row, so det[T, q] has the sign of the
// permutation taking T's rows to S's vertex positions, S being positive.
// Expanding det[T - t_0, q - t_0] along row k gives (-1)^(k+d) (q_k - c)
// det_H(T), and q_k > c (q_k < c for a facet taken from below, with q its
// cell's off vertex): the cell is flipped (its last two vertices swapped)
// when that sign is negative. Every cell is positively oriented in
// the remaining axes, in their order.
#ifndef DIAMESH_CORE_SURFACE_AXIS_SLICE_H_
#define DIAMESH_CORE_SURFACE_AXIS_SLICE_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/grid/point_mesh.h"
#include "core/grid/simplex_mesh.h"

namespace diamesh {

// The plane x_axis = numerator / denominator, in the unit cube's
// coordinates; axis is 0-based among the mesh's original axes.
struct AxisCut {
  int axis = 0;
  int64_t numerator = 0;
  int64_t denominator = 1;  // > 0
  double value() const { return double(numerator) / double(denominator); }
};

// An axis's name: 1..dim or one of x, y, z, t (axes 1 to 4). Returns it
// 0-based; INVALID_ARGUMENT "axis 'w' is not 1..4 or x, y, z, t" or "axis 5
// is outside 1..4 for a mesh of dim 4".
absl::StatusOr<int> ParseAxisName(std::string_view name, int dim);

// "AXIS=VALUE": AXIS as ParseAxisName; VALUE a
// decimal number in [0, 1] with at most 9 digits after the point (kept
// exactly). INVALID_ARGUMENT naming the text otherwise.
absl::StatusOr<AxisCut> ParseAxisCut(std::string_view text, int dim);

// The mesh cut by every plane in cuts (distinct axes, fewer than mesh.dim),
// in order. [in] values: empty or one per vertex, interpolated linearly
// onto the cut's points. The result's points drop the cut axes (the others
// keep their order); its cells carry the level and diamond class of the
// simplex they were cut from when the mesh has them. INVALID_ARGUMENT for
// a repeated or out-of-range axis, a value outside [0, 1], or (only with
// several cuts of many digits) arithmetic past 128 bits.
absl::StatusOr<PointMesh> SliceMesh(const SimplexMesh& mesh, const std::vector<AxisCut>& cuts,
                                    const std::vector<float>& values = {});

}  // namespace diamesh

#endif  // DIAMESH_CORE_SURFACE_AXIS_SLICE_H_
