// One cube's share of Algorithm 2 (triangulate.h) as diamond parts, the
// unit of the encoding (diamond_encoding.h): for incremental updates, a
// mesh's records are the union of its cubes' parts, and each part lies in
// one cube only (its sector).
#ifndef DIAMESH_CORE_ENCODING_CUBE_PARTS_H_
#define DIAMESH_CORE_ENCODING_CUBE_PARTS_H_

#include <cstdint>
#include <functional>
#include <vector>

#include "absl/status/statusor.h"
#include "core/bisection/triangulate.h"
#include "core/cubes/cube_tree.h"
#include "core/encoding/diamond_encoding.h"
#include "core/grid/hypercube.h"

namespace diamesh {

// A diamond part: the record key (CentreKey) and the mask bit.
struct DiamondPart {
  uint64_t key;
  int bit;
  friend bool operator==(const DiamondPart&, const DiamondPart&) = default;
};

// [in] grid: the vertex grid level (> cube.level).
// [in] is_vertex(PackPoint(d, p)): whether p is a corner of some cube.
// [in] refine_every_cube_centre: the variant of TriangulateOptions.
// [out] parts: appended.
void AppendCubeParts(int d, int grid, const Cube& cube,
                     const std::function<bool(uint64_t)>& is_vertex,
                     bool refine_every_cube_centre, std::vector<DiamondPart>& parts);

// The records of Triangulate(mesh, options)'s mesh, equal to
// EncodeSimplices of it, without making the simplices: each cube's groups
// of Algorithm 2 (with the refined faces Triangulate finds, as
// Triangulator::ForEachRefinedFaces hands them) are parts as in
// AppendCubeParts, and the parts merge by key. A group's mask bit depends
// only on the group and on the parity of the cube's position (the
// orientation of its frame), so it is found once per pair. Errors:
// Triangulate's checks.
absl::StatusOr<DiamondRecords> EncodeCubes(const CubeMesh& mesh,
                                           const TriangulateOptions& options = {});

// The parts a change of a CubeTree removed and added: the parts of every
// cube whose triangulation the change may alter (the removed and added
// cubes, and the leaves around each vertex that appeared or disappeared),
// before and after, with the unchanged ones cancelled.
// [in] tree: after the change. [in] change: as Split or Merge returned it.
struct PartsDelta {
  std::vector<DiamondPart> removed;
  std::vector<DiamondPart> added;
};
PartsDelta CubePartsDelta(const CubeTree& tree, const CubeTree::Change& change,
                          bool refine_every_cube_centre = false);

}  // namespace diamesh

#endif  // DIAMESH_CORE_ENCODING_CUBE_PARTS_H_
