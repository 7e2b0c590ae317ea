// The .cubes text format: the leaves of a nested hypercubic mesh.
//
//   diamesh-cubes 1
//   dim D
//   L i_1 ... i_D        one line per cube, in any order
//
// A cube of level L at integer position (i_1, ..., i_D), 0 <= i_k < 2^L, is
// the product of [i_k / 2^L, (i_k + 1) / 2^L] (hypercube.h). Blank lines and
// lines whose first non-blank character is '#' are ignored anywhere. The last
// line may lack its newline.
#ifndef DIAMESH_CORE_IO_CUBES_FORMAT_H_
#define DIAMESH_CORE_IO_CUBES_FORMAT_H_

#include <cstdint>
#include <istream>
#include <ostream>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/grid/cube_mesh.h"

namespace diamesh {

inline constexpr std::string_view kCubesMagic = "diamesh-cubes";
inline constexpr int kCubesVersion = 1;

// [in] is: read to its end. [in] source_name: names the input in messages.
// [out] line_numbers: when not null, receives the 1-based line of each cube
// of the result (same indices as the result's cubes).
// Returns the cubes in Morton order (a file in another order is sorted,
// O(n)); the mesh is valid (ValidateCubeMesh).
// On the first problem returns INVALID_ARGUMENT with one line
//   SOURCE:LINE: what is wrong
// (bad header or version, missing or unsupported dim, a cube line with the
// wrong number of fields or a non-integer, a level or an index out of range,
// overlapping cubes (naming both lines), cubes that leave a gap, no cubes,
// a partial last line), or DATA_LOSS when the stream fails.
absl::StatusOr<CubeMesh> ReadCubes(std::istream& is, std::string_view source_name,
                                   std::vector<int64_t>* line_numbers = nullptr);

// [in] mesh: supported dim, cubes in range. [out] os: receives the mesh in
// the mesh's order; the caller checks os's state afterwards.
void WriteCubes(const CubeMesh& mesh, std::ostream& os);

}  // namespace diamesh

#endif  // DIAMESH_CORE_IO_CUBES_FORMAT_H_
