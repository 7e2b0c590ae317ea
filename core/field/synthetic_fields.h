// Scalar fields the project generates itself, sampled on the vertex grid of
// level N (grid_sampling.h): (2^N + 1)^d samples, sample c at x = c / 2^N in
// [0,1]^d. Values are computed in double and stored as float.
//
//   kSphere (d in [2, 6]): signed distance to a sphere of radius 0.3,
//     negative inside. d = 2, 3: centre (0.5, ..., 0.5), f = |x - 0.5| - 0.3.
//     d >= 4: a time-varying volume: the last axis is time t = x_{d-1} and the
//     sphere lives in the first d-1 axes with its centre moving along x,
//     centre = (0.3 + 0.4 t, 0.5, ..., 0.5); in 4D a 3D ball moving from
//     x = 0.3 to x = 0.7.
//   kTorus (d in [2, 6]): signed distance to a torus: the set at distance
//     r = 0.1 from the circle of radius R = 0.3 around (0.5, 0.5) in the
//     plane of the first two axes (at 0.5 on the other axes):
//       f = sqrt((rho - R)^2 + sum_{k>=2} (x_k - 0.5)^2) - r,
//       rho = |(x_0, x_1) - (0.5, 0.5)|.
//     In 3D the classic torus around the z axis; in 2D an annulus.
//   kMarschnerLobb (d = 3): Marschner & Lobb (1994), with f_M = 6 and
//     alpha = 0.25, on p = 2x - 1 in [-1, 1]^3:
//       f = (1 - sin(pi z / 2) + alpha (1 + rho_r(sqrt(x^2 + y^2))))
//           / (2 (1 + alpha)),  rho_r(r) = cos(2 pi f_M cos(pi r / 2)).
//     Values in [0, 1].
//   kHydrogen (d = 3): the probability density |psi_320|^2 of the hydrogen
//     3d_z^2 orbital (n = 3, l = 2, m = 0), which has two lobes along z and
//     a ring in the xy plane. With the nucleus at the centre and the cube
//     spanning [-20, 20]^3 Bohr radii (q = 40 (x - 0.5)):
//       |psi_320|^2 ~ (3 q_z^2 - |q|^2)^2 exp(-2 |q| / 3),
//     scaled so that its maximum (on the z axis at |q| = 6) is 1.
#ifndef DIAMESH_CORE_FIELD_SYNTHETIC_FIELDS_H_
#define DIAMESH_CORE_FIELD_SYNTHETIC_FIELDS_H_

#include <optional>
#include <string_view>

#include "absl/status/statusor.h"
#include "core/field/scalar_field.h"

namespace diamesh {

enum class SyntheticKind { kSphere, kTorus, kMarschnerLobb, kHydrogen };

// "sphere", "torus", "marschner-lobb", "hydrogen"; nullopt otherwise.
std::optional<SyntheticKind> ParseSyntheticKind(std::string_view name);
std::string_view SyntheticKindName(SyntheticKind kind);
// "sphere, torus, marschner-lobb, hydrogen", for messages.
inline constexpr std::string_view kSyntheticKindNames =
    "sphere, torus, marschner-lobb, hydrogen";

// The function itself at a point x of [0,1]^d ([in] x has d entries).
double SyntheticValue(SyntheticKind kind, int d, const double* x);

// [in] d: as listed above for the kind. [in] N: CheckVertexGridLevel(d, N).
// INVALID_ARGUMENT naming the kind and the problem otherwise.
absl::StatusOr<ScalarField> SampleSynthetic(SyntheticKind kind, int d, int N);

}  // namespace diamesh

#endif  // DIAMESH_CORE_FIELD_SYNTHETIC_FIELDS_H_
