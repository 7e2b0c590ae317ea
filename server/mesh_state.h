// The in-memory state of one mesh, and the operations that change it.
//
// State (rebuilt from the store at startup, see Load):
//   - the descriptor (diamesh.v1.Mesh: kind, d, N, storage, field spec,
//     version, counts);
//   - CUBES: a CubeTree (max_level N, vertex grid N + 1), always edge-
//     balanced; DIAMONDS: a DiamondHierarchy over the grid N;
//   - the diamond records of the current mesh (key -> mask), for both kinds,
//     whatever the storage form (an EXPLICIT-only mesh rebuilds them from
//     the keys of its explicit simplices, which name their part);
//   - CUBES: how many simplex corners use each vertex (for the vertex count;
//     for DIAMONDS the count is 2^d + refined diamonds);
//   - the field on the (2^N+1)^d grid, if it has samples.
//
// Concurrency. Writers (Refine, ReplaceCubes, SetField, Delete) hold the
// mesh's write mutex for the whole operation, so a mesh's changes are
// serialized. A change is computed on the in-memory structures, encoded in
// one WriteBatch (records, cubes, explicit simplices, descriptor with
// version + 1), written with WriteOptions.sync = Limits::sync, and only then
// made visible (records map, counts, published descriptor) and answered; if
// anything fails before the write succeeds, the in-memory structures are
// reverted (CubeTree::Revert; hierarchy: coarsen what was refined, refine
// what was coarsened) and nothing is written. Readers (View: Extract, Stats,
// GetMesh) never take the write mutex: they copy one kept version (descriptor,
// field, RocksDB snapshot) under a small mutex held for microseconds,
// and read the store through the snapshot. The snapshots of the last
// kKeptVersions committed versions are kept, so a reader can name one; after
// a restart only the current version is held. A kept version is one state:
// its descriptor, snapshot and field. Versions that share the current field
// share it in memory; when SetField replaces it, the older versions drop
// their pointer (a field can take gigabytes) and Read loads their field
// from their snapshot, which still holds it, without any lock held.
//
// A request that changes nothing (e.g. refining what is already refined)
// commits nothing and answers the current version.
#ifndef DIAMESH_SERVER_MESH_STATE_H_
#define DIAMESH_SERVER_MESH_STATE_H_

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "core/cubes/cube_tree.h"
#include "core/cubes/size_estimate.h"
#include "core/field/scalar_field.h"
#include "core/hierarchy/diamond_hierarchy.h"
#include "diamesh/v1/mesh_service.pb.h"
#include "server/refine_answer.h"
#include "server/request_parsing.h"
#include "store/mesh_reader.h"
#include "store/mesh_store.h"
#include "store/mesh_writer.h"

namespace diamesh::server {

struct Limits {
  // The most simplices (and cubes) a mesh may have. RESOURCE_EXHAUSTED
  // beyond, decided from an estimate of the result before the work where
  // one exists (see CheckCellLimit and the operations below).
  uint64_t max_cells = 50'000'000;
  bool sync = true;
  // The gRPC message limit: an Extract chunk and a Refine answer's
  // messages stay below it.
  size_t max_message_bytes = size_t{64} << 20;
};

inline constexpr size_t kKeptVersions = 16;

// OK unless the estimate is exact or a lower bound and over the limit; then
// RESOURCE_EXHAUSTED, one line naming both: "WHAT would make [at least] N
// UNIT, over the server's limit of L (--max_cells)". An upper bound
// (kAtMost) is never refused here: a loose bound must not turn away what
// fits; the caller runs the step and checks the exact count after it.
absl::Status CheckCellLimit(std::string_view what, const CountEstimate& estimate,
                            std::string_view unit, uint64_t limit);

// OK for a name of 1..128 characters of [A-Za-z0-9_.-]; INVALID_ARGUMENT
// naming `field` otherwise.
absl::Status ValidateMeshName(const std::string& name, const char* field = "name");

class MeshState {
 public:
  // What a reader sees: one committed version, all of it of that version.
  struct View {
    diamesh::v1::Mesh mesh;  // the descriptor as that version committed it
    uint64_t version = 0;    // the version the snapshot holds
    std::shared_ptr<const rocksdb::Snapshot> snapshot;
    std::shared_ptr<const ScalarField> field;  // that version's; null without samples
  };

  // INVALID_ARGUMENT naming the field for a bad request (name, dim,
  // max_level, kind, storage, field).
  static absl::Status ValidateCreate(const diamesh::v1::CreateMeshRequest& req);
  // Builds the initial mesh (CUBES: the root cube triangulated on grid N+1;
  // DIAMONDS: the unrefined root diamond), samples a synthetic field, and
  // commits it all as version 1 in one batch. The initial mesh has d!
  // simplices (both kinds): RESOURCE_EXHAUSTED before anything is built
  // when that is over limits.max_cells. (dim and max_level are checked by
  // ValidateCreate: INVALID_ARGUMENT giving the range; a synthetic field's
  // (2^N+1)^d samples are bounded there by kMaxVolumeSamples.)
  static absl::StatusOr<std::unique_ptr<MeshState>> Create(
      MeshStore* store, uint32_t id, const diamesh::v1::CreateMeshRequest& req,
      const Limits& limits);
  // Rebuilds the state of a stored mesh. DATA_LOSS when the stored data are
  // inconsistent.
  static absl::StatusOr<std::unique_ptr<MeshState>> Load(MeshStore* store, uint32_t id,
                                                         const diamesh::v1::Mesh& descriptor,
                                                         const Limits& limits);
  // A mesh that failed to load: every operation but Delete returns error.
  static std::unique_ptr<MeshState> Broken(MeshStore* store, uint32_t id,
                                           const diamesh::v1::Mesh& descriptor,
                                           absl::Status error, const Limits& limits);

  uint32_t id() const { return id_; }
  const std::string& name() const { return name_; }
  int dim() const { return d_; }
  int max_level() const { return N_; }
  int grid() const { return grid_; }
  diamesh::v1::MeshKind kind() const { return kind_; }
  bool stores_diamonds() const;
  bool stores_explicit() const;

  // The published descriptor. NOT_FOUND once deleted; the load error for a
  // broken mesh.
  absl::StatusOr<diamesh::v1::Mesh> Descriptor() const;
  // The descriptor for ListMeshes (also for a broken mesh, as stored);
  // nullopt once deleted.
  std::optional<diamesh::v1::Mesh> ListEntry() const;
  // version 0: the latest; otherwise OUT_OF_RANGE unless still held. The
  // field of a version older than the last field change is read from that
  // version's snapshot (DATA_LOSS if it cannot be).
  absl::StatusOr<View> Read(uint64_t version) const;

  // Applies one Refine request (see the service's contract) and returns
  // what it did (version, counts, the changed records and their expanded
  // parts), for WriteRefineAnswer. On error nothing has changed.
  // Limits (RESOURCE_EXHAUSTED, nothing changed, the message giving the
  // estimate and the limit):
  //   - refine_box on CUBES: before any split, the level-L cells meeting the
  //     box times d! (each ends up covered by leaves of level >= L, each
  //     leaf has >= d! simplices, Theorem 5.1), a lower bound;
  //   - refine_box on DIAMONDS: before any refinement, vol(box) 2^(dL) d!
  //     (the simplices of diamonds of cube level >= L cover the box and
  //     have volume <= 2^(-dL) / d!), a lower bound;
  //   - while applying any operation: the running count, a lower bound of
  //     the result since refinement only adds simplices (CUBES also stops a
  //     balancing cascade once the cubes times d! pass the limit);
  //   - before commit: the exact count of the result.
  // refine_point and refine_diamond change O(L 3^d) cells, and
  // refine_to_error depends on the field: no estimate better than the
  // running count exists before the work.
  // A change whose simplices fail CheckSimplexDelta (core/validate/delta_check.h:
  // volume balance, face pairing) is refused with INTERNAL naming what
  // failed, and nothing is committed.
  // The answer holds what the change did (committed, or nothing for a
  // request that changed nothing); WriteRefineAnswer sends it.
  absl::StatusOr<RefineAnswer> Refine(const diamesh::v1::RefineRequest& request,
                                      const InterruptCheck& interrupt);
  // CUBES only: replaces the mesh by these cubes (validated, edge-balanced,
  // triangulated), as one new version. Limits, each checked before the step
  // it guards (RESOURCE_EXHAUSTED giving the estimate and the limit; nothing
  // changed): the input's cubes times d! (a lower bound, Theorem 5.1); an
  // upper bound from BalancedCubesBound, only to skip the next checks when
  // it fits; after balancing, the balanced cubes times d!, then the exact
  // ClosedFormSimplexCount before triangulating.
  absl::StatusOr<diamesh::v1::Mesh> ReplaceCubes(const CubeMesh& cubes);
  // Stores the field samples ([in] a field on the (2^N+1)^d grid) as one new
  // version; the field spec becomes `uploaded`.
  absl::StatusOr<diamesh::v1::Mesh> SetField(ScalarField field);
  // Deletes every key of the mesh and its descriptor in one batch.
  absl::Status Delete();

  // Tests only: called in each Refine commit on its record changes before
  // they are checked (CheckSimplexDelta) and written, so that a test can
  // inject a corrupt change and see it refused. Null in the server.
  using CommitHook = std::function<void(std::vector<RecordChange>&)>;
  void SetCommitHookForTesting(CommitHook hook);

  ~MeshState();

 private:
  MeshState() = default;
  struct Delta;
  struct CubesBuild;

  static absl::StatusOr<CubesBuild> BuildCubes(int d, int N, const CubeMesh& cubes,
                                               const Limits& limits);
  void InitConstants(uint32_t id, const diamesh::v1::Mesh& m);
  absl::Status Usable() const ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_);
  void Publish(std::shared_ptr<const rocksdb::Snapshot> snapshot)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_);

  // RESOURCE_EXHAUSTED when applying delta would pass limits_.max_cells.
  absl::Status CheckSimplexLimit(const Delta& delta) const ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_);
  // Operations on the structures, recording what to undo in delta.
  absl::Status SplitLeaf(const Cube& leaf, Delta& delta) ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_);
  absl::Status MergeCube(const Cube& parent, Delta& delta) ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_);
  absl::Status RefineDiamond(const Point& c, Delta& delta) ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_);
  absl::Status CoarsenDiamond(const Point& c, Delta& delta) ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_);
  absl::Status ApplyOperation(const diamesh::v1::RefineRequest& request,
                              const InterruptCheck& interrupt, Delta& delta)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_);
  void Revert(Delta& delta) ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_);
  // Commit, in its steps: the records that change (sorted, each once);
  // the change's invariants and the cell limit; the vertex count after it
  // (CUBES: with the change of each vertex's uses); then one batch written,
  // and only then the in-memory state and the published version.
  using VertexDelta = absl::flat_hash_map<uint64_t, int64_t>;
  absl::StatusOr<std::vector<RecordChange>> CollectChanges(const Delta& delta) const
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_);
  absl::Status CheckChange(const ExpandedChange& change) const
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_);
  absl::StatusOr<uint64_t> VerticesAfter(const ExpandedChange& change, VertexDelta* uses) const
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_);
  absl::StatusOr<RefineAnswer> Commit(Delta& delta, const InterruptCheck& interrupt)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_);
  void FillCounts(diamesh::v1::MeshCounts* counts) const ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_);
  void PutRecordsAndExplicit(rocksdb::WriteBatch& batch, const RecordMap& records) const;

  MeshStore* store_ = nullptr;
  Limits limits_;
  uint32_t id_ = 0;
  std::string name_;
  int d_ = 0, N_ = 0, grid_ = 0;
  diamesh::v1::MeshKind kind_ = diamesh::v1::MESH_KIND_UNSPECIFIED;
  diamesh::v1::StorageForm storage_ = diamesh::v1::STORAGE_FORM_DIAMOND;

  // Writer state.
  mutable absl::Mutex write_mu_;
  absl::Status broken_ ABSL_GUARDED_BY(write_mu_);
  bool deleted_ ABSL_GUARDED_BY(write_mu_) = false;
  diamesh::v1::Mesh current_ ABSL_GUARDED_BY(write_mu_);  // descriptor of the latest committed version
  std::optional<CubeTree> tree_ ABSL_GUARDED_BY(write_mu_);
  std::optional<DiamondHierarchy> hierarchy_ ABSL_GUARDED_BY(write_mu_);
  RecordMap records_ ABSL_GUARDED_BY(write_mu_);
  CommitHook commit_hook_ ABSL_GUARDED_BY(write_mu_);
  absl::flat_hash_map<uint64_t, uint32_t> vertex_uses_ ABSL_GUARDED_BY(write_mu_);  // CUBES
  uint64_t simplices_ ABSL_GUARDED_BY(write_mu_) = 0;
  uint64_t vertices_ ABSL_GUARDED_BY(write_mu_) = 0;
  std::shared_ptr<const ScalarField> field_ ABSL_GUARDED_BY(write_mu_);
  ValueRange field_range_ ABSL_GUARDED_BY(write_mu_);

  // Published state (pub_mu_ is held briefly; readers take only this one).
  mutable absl::Mutex pub_mu_;
  diamesh::v1::Mesh published_ ABSL_GUARDED_BY(pub_mu_);
  bool pub_deleted_ ABSL_GUARDED_BY(pub_mu_) = false;
  absl::Status pub_broken_ ABSL_GUARDED_BY(pub_mu_);
  struct KeptVersion {
    uint64_t version = 0;
    std::shared_ptr<const rocksdb::Snapshot> snapshot;
    diamesh::v1::Mesh descriptor;
    // Null when the version has no field samples, or when its field is no
    // longer the current one (then read from snapshot).
    std::shared_ptr<const ScalarField> field;
    bool has_field = false;
  };
  std::deque<KeptVersion> versions_ ABSL_GUARDED_BY(pub_mu_);
};

}  // namespace diamesh::server

#endif  // DIAMESH_SERVER_MESH_STATE_H_
