// The state of one mesh, and the operations that change it.
//
// What is resident, from the open on (Load reads nothing but the descriptor
// and takes a snapshot, so opening costs the same whatever the mesh's size):
//   - the descriptor (diamesh.v1.Mesh: kind, d, N, storage, field spec,
//     version, counts), and the kept versions (below).
// The structures a change needs, loaded from the store by the first change
// after the open or after an eviction (LoadStructures), and dropped by Evict:
//   - CUBES: a CubeTree (max_level N, vertex grid N + 1), always edge-
//     balanced, and how many simplex corners use each vertex (for the vertex
//     count); DIAMONDS: a DiamondHierarchy over the grid N (the vertex count
//     is 2^d + refined diamonds);
//   - EXPLICIT-only storage: the diamond records, rebuilt from the keys of
//     the explicit simplices (they name their part). Every other mesh keeps
//     its records only in the store: a change reads the pages it touches.
// The field on the (2^N+1)^d grid, if it has samples, is loaded by the
// first reader or change that needs it, and dropped by Evict as well.
// Checks: LoadStructures checks what it reads (DATA_LOSS, and the mesh is
// broken from then on); readers check every page they decode.
//
// Concurrency. Writers (Refine, ReplaceCubes, SetField, Delete, Evict) hold
// the mesh's write mutex for the whole operation, so a mesh's changes are
// serialized. A change is computed on the in-memory structures, encoded in
// one WriteBatch (records, cubes, explicit simplices, descriptor with
// version + 1), written with WriteOptions.sync = Limits::sync, and only then
// made visible (counts, published descriptor) and answered; if anything
// fails before the write succeeds, the in-memory structures are reverted
// (CubeTree::Revert; hierarchy: coarsen what was refined, refine what was
// coarsened) and nothing is written. Readers (View: Extract, Stats,
// GetMesh) never take the write mutex: they copy one kept version
// (descriptor, field, RocksDB snapshot) under a small mutex held for
// microseconds, and read the store through the snapshot. The snapshots of
// the last kKeptVersions committed versions are kept, so a reader can name
// one; after a restart only the current version is held. Eviction keeps
// them: a reader of an evicted mesh gets the same answers. A kept version is
// one state: its descriptor, snapshot and field. Versions that share the
// current field share it in memory; when SetField replaces it, the older
// versions drop their pointer (a field can take gigabytes) and Read loads
// their field from their snapshot, which still holds it, without any lock
// held.
//
// A request that changes nothing (e.g. refining what is already refined)
// commits nothing and answers the current version.
#ifndef DIAMESH_SERVER_MESH_STATE_H_
#define DIAMESH_SERVER_MESH_STATE_H_

#include <atomic>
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
// UNIT, over the server's limit of L (--max-cells)". An upper bound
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
  // Opens a stored mesh: the descriptor and a snapshot, nothing else (see
  // above). DATA_LOSS for an impossible descriptor.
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
  // changed): the input's cubes times d! (a lower bound, Theorem 5.1); the
  // balanced cubes times d!, counted by the balancer before it builds them;
  // then the exact ClosedFormSimplexCount before triangulating, when
  // Theorem 5.1's upper bound is over.
  absl::StatusOr<diamesh::v1::Mesh> ReplaceCubes(const CubeMesh& cubes);
  // Stores the field samples ([in] a field on the (2^N+1)^d grid) as one new
  // version; the field spec becomes `uploaded`.
  absl::StatusOr<diamesh::v1::Mesh> SetField(ScalarField field);
  // Deletes every key of the mesh and its descriptor in one batch.
  absl::Status Delete();

  // Memory: an estimate of what the structures and the fields held now
  // take (container capacities times their slot sizes), in bytes.
  size_t ResidentBytes() const;
  // Drops the structures and every held field, unless a writer holds the
  // mesh (then false, nothing done). Kept versions stay: readers see no
  // change, and the next change loads the structures again.
  bool Evict();
  // When the mesh was last used, in the caller's ticks (for eviction order).
  void Touch(uint64_t tick) { last_used_.store(tick, std::memory_order_relaxed); }
  uint64_t last_used() const { return last_used_.load(std::memory_order_relaxed); }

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
  // Loads the structures if they are not held (see above); a DATA_LOSS
  // breaks the mesh. Then the field, if the mesh has samples, when
  // with_field.
  absl::Status LoadStructures(bool with_field) ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_);
  // The estimate of ResidentBytes for the structures.
  size_t StructureBytes() const ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_);
  // The records of the latest version at these keys (sorted, distinct):
  // [out] changes, one per key, old_mask and had set, new_mask = old_mask;
  // pages: the pages read (diamond storage).
  absl::Status ReadRecords(const std::vector<uint64_t>& keys, std::vector<RecordChange>* changes,
                           RecordPages* pages) const ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_);
  // The centre keys of every record of the latest version, in key order.
  absl::StatusOr<std::vector<uint64_t>> AllRecordKeys() const
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_);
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
  absl::StatusOr<std::vector<RecordChange>> CollectChanges(const Delta& delta, RecordPages* pages) const
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_);
  absl::Status CheckChange(const ExpandedChange& change) const
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_);
  absl::StatusOr<uint64_t> VerticesAfter(const ExpandedChange& change, VertexDelta* uses) const
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_);
  absl::StatusOr<RefineAnswer> Commit(Delta& delta, const InterruptCheck& interrupt)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_);
  void FillCounts(diamesh::v1::MeshCounts* counts, uint64_t diamonds) const ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_);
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
  CommitHook commit_hook_ ABSL_GUARDED_BY(write_mu_);
  // The structures (see above), held when loaded_.
  bool loaded_ ABSL_GUARDED_BY(write_mu_) = false;
  std::optional<CubeTree> tree_ ABSL_GUARDED_BY(write_mu_);
  std::optional<DiamondHierarchy> hierarchy_ ABSL_GUARDED_BY(write_mu_);
  RecordMap explicit_records_ ABSL_GUARDED_BY(write_mu_);  // EXPLICIT-only storage
  absl::flat_hash_map<uint64_t, uint32_t> vertex_uses_ ABSL_GUARDED_BY(write_mu_);  // CUBES
  std::atomic<size_t> structure_bytes_{0};  // StructureBytes() after the last change
  std::atomic<uint64_t> last_used_{0};
  uint64_t simplices_ ABSL_GUARDED_BY(write_mu_) = 0;
  uint64_t vertices_ ABSL_GUARDED_BY(write_mu_) = 0;
  // The latest version's field, once loaded (null without samples, or not
  // loaded yet: see current_.has_field_samples()).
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
  mutable std::deque<KeptVersion> versions_ ABSL_GUARDED_BY(pub_mu_);  // Read caches fields
};

}  // namespace diamesh::server

#endif  // DIAMESH_SERVER_MESH_STATE_H_
