// Algorithm 2 (TRIANGULATEHYPERCUBICMESH) of Weiss & De Floriani: the
// conforming bisection (RSB) triangulation Sigma_h of an edge-balanced
// nested hypercubic mesh.
//
// Each cube starts as its 0-diamond (its d! Kuhn simplices). Every edge
// whose midpoint is a vertex of the mesh has its (d-1)-diamond refined
// inside the cube, after its ancestors inside the closed cube (Algorithm 3).
// The midpoint test of Algorithm 1's vertex cache is answered by the
// equivalent test on split tree nodes (see triangulate.cc), whose hash sets
// are 2^d - 1 times smaller; VertexCache is the literal Algorithm 1 and the
// tests check the two agree. Inside the cube the closure stops at the cube's own
// 0-diamond: its parents sit at the cube's corners and count as refined.
// The ancestors of an edge's diamond inside the cube are exactly the faces
// that contain the edge, so a face of the cube is refined iff it contains
// a refined edge, and the cube's simplices follow from a table per d
// (cube_template.h).
#ifndef DIAMESH_CORE_BISECTION_TRIANGULATE_H_
#define DIAMESH_CORE_BISECTION_TRIANGULATE_H_

#include <functional>

#include "absl/status/statusor.h"
#include "core/grid/cube_mesh.h"
#include "core/grid/simplex_mesh.h"
#include "core/util/huge_page_vector.h"
#include "core/util/radix_sort.h"
#include "core/util/recent_keys.h"

namespace diamesh {

struct TriangulateOptions {
  // Fill SimplexMesh::level and ::diamond_class.
  bool cell_data = true;
  // Check that the input is a valid edge-balanced mesh first (O(n log n)).
  bool validate = true;
  // Refine every cube's own 0-diamond, even when no edge is refined (the
  // variant that matches the counts of the paper's Table 1; it contradicts
  // the paper's Figure 7a). Off by default: Algorithm 2 as written.
  bool refine_every_cube_centre = false;
  // The vertex grid level; 0 means MaxLevelOf(mesh) + 1, the smallest that
  // works. A larger one (<= MaxGridLevel(d)) keeps keys stable across
  // meshes of one fixed maximum level.
  int grid = 0;
};

// [in] mesh: edge-balanced (checked when options.validate).
// Returns INVALID_ARGUMENT for an invalid or unbalanced mesh, or a grid
// option that is too small or too large; RESOURCE_EXHAUSTED when the cubes
// have 2^31 or more corner and face-centre slots in all. Vertices: the
// cube corners and face centres sorted by (last axis, ..., first axis),
// then the cube centres in cube order.
absl::StatusOr<SimplexMesh> Triangulate(const CubeMesh& mesh,
                                        const TriangulateOptions& options = {});

// Triangulate with scratch buffers kept between calls: a warm run reuses
// its own and out's memory instead of faulting in fresh pages (which costs
// more than the triangulation itself on large meshes). Not thread-safe; use
// one per thread.
class Triangulator {
 public:
  // As Triangulate; [out] out: replaced, its capacity reused.
  absl::Status Run(const CubeMesh& mesh, const TriangulateOptions& options, SimplexMesh& out);

  // Run's first pass alone, for what needs Algorithm 2's choices but not
  // its simplices (EncodeCubes): checks as Run does, then hands each cube's
  // refined template faces to fn(cube index, refined), in order; refined
  // has CubeTemplateFor(d).words words, in the template's canonical
  // orientation (CubeFrameOf maps it to the cube). [out] grid: the vertex
  // grid level Run would use.
  absl::Status ForEachRefinedFaces(const CubeMesh& mesh, const TriangulateOptions& options,
                                   const std::function<void(size_t, const uint64_t*)>& fn,
                                   int* grid);

 private:
  HugeBuffer<uint64_t> refined_words_;
  HugeBuffer<KeyValue> items_, scratch_;
  HugeBuffer<uint32_t> ids_;
  std::vector<uint64_t> vertex_keys_;
  RecentKeys<KeyValue> recent_;  // point key -> its first slot
};

}  // namespace diamesh

#endif  // DIAMESH_CORE_BISECTION_TRIANGULATE_H_
