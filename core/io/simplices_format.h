// The .simplices text format: an indexed simplicial mesh on an integer grid.
//
//   diamesh-simplices 1
//   dim D
//   grid K
//   vertices V
//   c_1 ... c_D          V lines: integer coordinates; the point is c / 2^K
//   simplices S
//   v_0 ... v_D          S lines: 0-based vertex indices
//
// Blank lines and lines whose first non-blank character is '#' are ignored
// anywhere. The last line may lack its newline. Per-simplex cell data
// (SimplexMesh::level, ::diamond_class) is not stored.
#ifndef DIAMESH_CORE_IO_SIMPLICES_FORMAT_H_
#define DIAMESH_CORE_IO_SIMPLICES_FORMAT_H_

#include <istream>
#include <ostream>
#include <string_view>

#include "absl/status/statusor.h"
#include "core/grid/simplex_mesh.h"

namespace diamesh {

inline constexpr std::string_view kSimplicesMagic = "diamesh-simplices";
inline constexpr int kSimplicesVersion = 1;

// [in] is: read to its end. [in] source_name: names the input in messages.
// Returns the mesh (without cell data) with D supported, 1 <= K <=
// MaxGridLevel(D), every coordinate in [0, 2^K] and every vertex index < V.
// Conformity is not checked (validate.h does). On the first problem returns
// INVALID_ARGUMENT with one line
//   SOURCE:LINE: what is wrong
// (bad header or version, dim or grid out of range, a line with the wrong
// number of fields or a non-integer, a coordinate or an index out of range,
// fewer or more lines than V or S announce, trailing garbage), or DATA_LOSS
// when the stream fails.
absl::StatusOr<SimplexMesh> ReadSimplices(std::istream& is,
                                          std::string_view source_name);

// [in] mesh: any mesh with dim >= 1. [out] os: receives the mesh; the
// caller checks os's state afterwards. Formats into large buffers: fast for
// millions of simplices.
void WriteSimplices(const SimplexMesh& mesh, std::ostream& os);

}  // namespace diamesh

#endif  // DIAMESH_CORE_IO_SIMPLICES_FORMAT_H_
