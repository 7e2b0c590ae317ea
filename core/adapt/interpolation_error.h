// The interpolation error of a cube or a diamond (Weiss & De Floriani 2010,
// Section 6): the largest |f - g| over the field's samples in the primitive's
// closed domain, g the linear (barycentric) interpolation of the field's
// values at the primitive's vertices over the primitive's own simplices.
//
// The field is a vertex grid of level N (grid_sampling.h): samples c in
// [0, 2^N]^d. A cube of level L <= N spans 2^(N-L) + 1 samples per axis.
// Its simplices are its Kuhn subdivision into d! simplices around the
// diagonal of its 0-diamond (diamond.h): with o = pos * 2^(N-L), the
// diagonal runs from the corner a with a_k = o_k + 2^(N-L) when pos_k is odd
// and a_k = o_k when it is even, to the opposite corner. (That is the spine
// of Diamond::FromCentre of the cube's centre on any grid that holds it.)
// A cube of level N has no samples but its corners: its error is 0.
//
// Closed form in a Kuhn simplex. Let h = 2^(N-L) and u_k in [0, h] the
// distance of the sample from a along axis k, F[m] the value at the corner
// reached from a by moving along the axes in the bit mask m. Sort
// u_{p1} >= ... >= u_{pd}; the sample lies in the simplex of the path
// p1, ..., pd and
//   g = F[0] + sum_j (u_{pj} / h) (F[m_j] - F[m_{j-1}]),
//   m_0 = 0, m_j = m_{j-1} | (1 << pj),
// i.e. the barycentric coordinates are 1 - u_{p1}/h, (u_{pj} - u_{p(j+1)})/h
// and u_{pd}/h. CubeError uses it row by row: along x, g is affine between
// the values of the other u's, so a row costs O(d) plus O(1) per sample.
//
// A diamond on the grid level N itself (its centre is a sample) covers the
// union of its simplices inside the domain (Diamond::ForEachSimplex); a
// class-0 diamond is a cube and uses CubeError. Otherwise each simplex's
// lattice points are found row by row with exact integer barycentric
// coordinates (the adjugate of its edge matrix), and g is the simplex's
// affine interpolant. Samples on shared faces count once per simplex;
// g is continuous there, so the maximum is the same.
//
// A diamond on grid N+1 (the grid of Sigma_d's hierarchy, error_refinement.h)
// has the same definition: the samples are the even points of grid N+1.
//  - Scale s >= 1: every vertex of its simplices is even, and halving the
//    coordinates is a similarity of the whole RSB hierarchy (class, tau and
//    the parents are read from bits s and s+1), so its error is that of the
//    grid-N diamond centred at c/2, of scale s-1.
//  - Scale 0 (side-1 sectors, i.e. level-N grid cells): the samples in its
//    domain are corners of level-N cells, and a corner of a cell that lies
//    in a simplex inside that cell is one of the simplex's vertices. g
//    equals f at every vertex that is a sample, whatever value a half-grid
//    vertex is given (e.g. InterpolateField's average), so the error is 0.
//    These diamonds (the children of grid N's finest, class d-1, scale 0)
//    are where the field's resolution ends.
#ifndef DIAMESH_CORE_ADAPT_INTERPOLATION_ERROR_H_
#define DIAMESH_CORE_ADAPT_INTERPOLATION_ERROR_H_

#include <limits>

#include "core/bisection/diamond.h"
#include "core/field/scalar_field.h"
#include "core/grid/hypercube.h"

namespace diamesh {

inline constexpr double kNoStop = std::numeric_limits<double>::infinity();

// [in] field: CheckVertexGrid(field, N) is OK (not checked here).
// [in] cube: level <= N, pos in range, in field.dim dimensions.
// [in] stop_above: the scan stops soon after a sample's error exceeds it
// (at the end of that row of samples) and returns the largest error seen,
// a lower bound of the maximum that is > stop_above; with kNoStop (or when
// no sample exceeds it) the result is the maximum.
// Returns the maximum of |f - g| over the cube's samples (absolute units).
double CubeError(const ScalarField& field, int N, const Cube& cube,
                 double stop_above = kNoStop);

// g of the cube at one of its samples ([in] p in the cube's closed domain),
// by the closed form above.
double CubeInterpolate(const ScalarField& field, int N, const Cube& cube,
                       const Point& p);

// [in] field as for CubeError. [in] diamond: diamond.grid() is N or N + 1
// (see above) and diamond.dim() == field.dim. [in] stop_above: as for
// CubeError. Returns the maximum of |f - g| over the samples in the
// diamond's domain.
double DiamondError(const ScalarField& field, int N, const Diamond& diamond,
                    double stop_above = kNoStop);

// The error as a fraction of the field's value range (0 when the range is
// empty). [in] range: field.range(), computed once by the caller.
inline double ErrorFraction(double error, const ValueRange& range) {
  const double span = range.span();
  return span > 0 ? error / span : 0.0;
}

}  // namespace diamesh

#endif  // DIAMESH_CORE_ADAPT_INTERPOLATION_ERROR_H_
