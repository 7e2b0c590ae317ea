// Putting a volume onto the vertex grid of level N that the paper uses:
// (2^N + 1)^d samples, sample c at the point c / 2^N of [0,1]^d, so that the
// corners of every cube of level <= N and the centres of every diamond of
// the hierarchy over grid N are samples.
//
// Rule. A volume of sides S_0..S_{d-1} goes onto the smallest grid with
// 2^N + 1 >= max_k S_k, i.e. N = ceil(log2(max S - 1)) (0 for S <= 2): a
// 64^3 volume gets N = 6 (65^3) and 256x256x128 gets N = 8 (257^3), as in
// Table 1. There is no resampling: the volume's sample (i, j, k, ...) is
// the grid's sample (i, j, k, ...); the grid points beyond the volume on
// some axis (c_k >= S_k) are filled by the Padding:
//   kClamp: the volume's sample at min(c_k, S_k - 1) on every axis (the last
//           sample repeated outward);
//   kZero:  0;
//   kMin:   the volume's minimum value.
#ifndef DIAMESH_CORE_FIELD_GRID_SAMPLING_H_
#define DIAMESH_CORE_FIELD_GRID_SAMPLING_H_

#include <cstdint>
#include <optional>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/field/scalar_field.h"

namespace diamesh {

enum class Padding { kClamp, kZero, kMin };

// "clamp", "zero", "min".
std::optional<Padding> ParsePadding(std::string_view name);

// The smallest N >= 0 with 2^N + 1 >= max_side ([in] max_side >= 1).
int VertexGridLevelFor(int64_t max_side);

// OK when a vertex grid of level N in dimension d is within the limits:
// N in [0, MaxLevel(d)] (cubes of level N must be addressable), 2^N + 1 <=
// kMaxVolumeSide and (2^N + 1)^d <= kMaxVolumeSamples. INVALID_ARGUMENT
// saying which limit otherwise.
absl::Status CheckVertexGridLevel(int d, int N);

// OK when the field is valid and has 2^N + 1 samples on every axis.
absl::Status CheckVertexGrid(const ScalarField& field, int N);

// [in] volume: a valid field. [in] padding: see the file comment.
// [out] N_out: when not null, the level chosen by the rule above.
// INVALID_ARGUMENT when the grid would exceed the limits.
absl::StatusOr<ScalarField> ToVertexGrid(const ScalarField& volume, Padding padding,
                                         int* N_out = nullptr);

// The same onto the grid of a given level N. INVALID_ARGUMENT when a side of
// the volume exceeds 2^N + 1 (the grid is never cropped) or N is out of
// range (CheckVertexGridLevel).
absl::StatusOr<ScalarField> ToVertexGridAtLevel(const ScalarField& volume, int N,
                                                Padding padding);

}  // namespace diamesh

#endif  // DIAMESH_CORE_FIELD_GRID_SAMPLING_H_
