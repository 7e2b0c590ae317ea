// A nested hypercubic mesh that stays balanced under local changes: the
// leaves in Morton order, plus how many leaves have each point as a corner
// (so Vertices(C) of Algorithm 1 is kept up to date).
//
// Split() refines a leaf and then every leaf that the balance condition
// forces (a ripple); each forced split is necessary, so a balanced tree
// stays the coarsest balanced refinement of what was asked for.
#ifndef DIAMESH_CORE_CUBES_CUBE_TREE_H_
#define DIAMESH_CORE_CUBES_CUBE_TREE_H_

#include <cstdint>
#include <vector>

#include "absl/container/btree_map.h"
#include "absl/container/flat_hash_map.h"
#include "absl/status/statusor.h"
#include "core/cubes/balance.h"
#include "core/grid/cube_mesh.h"

namespace diamesh {

class CubeTree {
 public:
  // What an operation did: the leaves it removed and added, and the points
  // that became (created) or stopped being (deleted) vertices.
  struct Change {
    std::vector<Cube> removed;
    std::vector<Cube> added;
    std::vector<uint64_t> created_vertices;  // packed points on grid()
    std::vector<uint64_t> deleted_vertices;
  };

  // [in] mesh: valid and balanced for connect; max_level >= MaxLevelOf(mesh),
  // <= MaxLevel(d). INVALID_ARGUMENT otherwise.
  static absl::StatusOr<CubeTree> Create(const CubeMesh& mesh, int max_level,
                                         Connectivity connect = Connectivity::kEdge);

  int dim() const { return d_; }
  int max_level() const { return max_level_; }
  // The vertex grid of the triangulation: one level finer than max_level.
  int grid() const { return max_level_ + 1; }
  size_t size() const { return leaves_.size(); }

  // The leaf holding the cell of level max_level at integer position cell.
  Cube Locate(const Point& cell) const;
  bool IsLeaf(const Cube& c) const;
  bool IsVertex(uint64_t packed_point) const { return corners_.contains(packed_point); }
  // The leaves whose closed domain contains p (a point on grid()).
  std::vector<Cube> LeavesAround(const Point& p) const;
  // The leaves that meet the closed box [lo, hi] of grid() coordinates.
  std::vector<Cube> LeavesInBox(const Point& lo, const Point& hi) const;

  // Splits the leaf, then every leaf the balance forces. INVALID_ARGUMENT if
  // leaf is not a leaf or is at max_level; RESOURCE_EXHAUSTED (and nothing
  // changed) if more than max_new_leaves leaves would be added.
  absl::StatusOr<Change> Split(const Cube& leaf, size_t max_new_leaves = SIZE_MAX);
  // Replaces the 2^d children of parent by parent. FAILED_PRECONDITION (and
  // nothing changed), with a message saying which, when parent is not a
  // node of the tree (a leaf holds it), is itself a leaf, has a child that
  // is not a leaf, or the result would not stay balanced; INVALID_ARGUMENT
  // for a level or position outside the tree's.
  absl::StatusOr<Change> Merge(const Cube& parent);
  // Undoes a change returned by Split or Merge (the last one applied).
  void Revert(const Change& change);

  CubeMesh ToMesh() const;  // Morton order
  // An estimate of the heap bytes the tree holds (slot sizes and absl's
  // per-slot overheads).
  size_t MemoryBytes() const;

 private:
  uint64_t AnchorOf(const Cube& c) const { return AnchorKey(d_, max_level_, c); }
  void Insert(const Cube& c, Change* change);
  void Erase(const Cube& c, Change* change);

  int d_ = 0;
  int max_level_ = 0;
  Connectivity connect_ = Connectivity::kEdge;
  absl::btree_map<uint64_t, uint8_t> leaves_;         // anchor key -> level
  absl::flat_hash_map<uint64_t, uint32_t> corners_;   // packed point -> leaves
};

}  // namespace diamesh

#endif  // DIAMESH_CORE_CUBES_CUBE_TREE_H_
