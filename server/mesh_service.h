// The gRPC handlers of diamesh.v1.MeshService (synchronous API), and the
// registry of meshes (name -> MeshState).
//
// Every handler: checks the bearer token (auth.h), validates its request
// (INVALID_ARGUMENT naming the field), finds the mesh (NOT_FOUND), runs, and
// writes one log line (request_log.h; Refine: one line per request and one
// for the stream). absl::Status codes map one to one onto gRPC codes.
//
//   CreateMesh   registry lock only to reserve the name and an id; the mesh
//                is built and committed outside it.
//   Refine       per request: MeshState::Refine under the mesh's write
//                mutex, then its answer (refine_answer.h) written after the
//                mutex is released, in messages of max_response_bytes;
//                a failed request gets its status in its one message
//                (version and counts of the unchanged mesh) and the stream
//                goes on; the stream itself ends OK unless the token is
//                wrong. Deadline and cancellation are checked inside long
//                operations (DEADLINE_EXCEEDED / CANCELLED, nothing changed).
//   UploadCubes  refuses (RESOURCE_EXHAUSTED, nothing changed) as soon as
//                the cubes received so far times d! pass max_cells, before
//                reading the rest; then MeshState::ReplaceCubes (its
//                checks before balancing and triangulating).
//   Extract      reads a snapshot (the current version, or a held one);
//                messages of exactly chunk_simplices simplices (the last one
//                shorter; at least one message, possibly empty, carrying the
//                version). chunk_simplices is clamped so that a message fits
//                max_message_bytes. Values only when asked and the version
//                has field samples: the field that version had (so too for
//                lod_error), not the latest UploadVolume's.
//                Vertices in coords, or packed_vertices when asked.
//                Memory: one message and one block of records (or of
//                explicit simplices) at a time, whatever the mesh's size;
//                lod_error rebuilds the hierarchy of the stored records,
//                O(the stored mesh), which max_cells bounds.
//   Stats        bytes per storage form, from RocksDB's approximations for
//                the mesh's key ranges: DIAMOND = "diamonds" CF (+ "cubes"
//                for CUBES meshes), EXPLICIT = "simplices" CF. With
//                compact, the memtables are flushed and the mesh's ranges
//                compacted first (MeshStore::CompactMesh).
#ifndef DIAMESH_SERVER_MESH_SERVICE_H_
#define DIAMESH_SERVER_MESH_SERVICE_H_

#include <atomic>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "absl/synchronization/mutex.h"
#include "diamesh/v1/mesh_service.grpc.pb.h"
#include "server/auth.h"
#include "server/mesh_state.h"
#include "server/request_log.h"
#include "store/mesh_store.h"

namespace diamesh::server {

class MeshServiceImpl final : public diamesh::v1::MeshService::Service {
 public:
  struct Options {
    Limits limits;
    std::string auth_token;  // empty: no authentication
    bool log = true;
    // The memory the meshes' structures and fields may hold together
    // (MeshState::ResidentBytes); 0 = no limit. See KeepWithinBudget.
    size_t cache_bytes = 0;
  };

  // Reads every stored mesh's descriptor, and nothing else: a mesh is opened
  // (MeshState::Load) by the first request that needs more than its
  // descriptor, so the server answers health, ListMeshes and GetMesh at once
  // whatever is stored. A mesh that fails to open is kept as broken (its
  // calls fail with the error, DATA_LOSS; it can be deleted).
  static absl::StatusOr<std::unique_ptr<MeshServiceImpl>> Create(MeshStore* store,
                                                                 const Options& options);

  grpc::Status CreateMesh(grpc::ServerContext* context, const diamesh::v1::CreateMeshRequest* request,
                          diamesh::v1::Mesh* response) override;
  grpc::Status GetMesh(grpc::ServerContext* context, const diamesh::v1::GetMeshRequest* request,
                       diamesh::v1::Mesh* response) override;
  grpc::Status ListMeshes(grpc::ServerContext* context, const diamesh::v1::ListMeshesRequest* request,
                          diamesh::v1::ListMeshesResponse* response) override;
  grpc::Status DeleteMesh(grpc::ServerContext* context, const diamesh::v1::DeleteMeshRequest* request,
                          diamesh::v1::DeleteMeshResponse* response) override;
  grpc::Status UploadCubes(grpc::ServerContext* context,
                           grpc::ServerReader<diamesh::v1::UploadCubesRequest>* reader,
                           diamesh::v1::UploadCubesResponse* response) override;
  grpc::Status UploadVolume(grpc::ServerContext* context,
                            grpc::ServerReader<diamesh::v1::UploadVolumeRequest>* reader,
                            diamesh::v1::UploadVolumeResponse* response) override;
  grpc::Status Refine(grpc::ServerContext* context,
                      grpc::ServerReaderWriter<diamesh::v1::RefineResponse,
                                               diamesh::v1::RefineRequest>* stream) override;
  grpc::Status Extract(grpc::ServerContext* context, const diamesh::v1::ExtractRequest* request,
                       grpc::ServerWriter<diamesh::v1::ExtractResponse>* writer) override;
  grpc::Status Stats(grpc::ServerContext* context, const diamesh::v1::StatsRequest* request,
                     diamesh::v1::StatsResponse* response) override;

  size_t num_meshes() const;
  // The sum of the open meshes' ResidentBytes.
  size_t ResidentBytes() const;
  // Tests only: the mesh's state (e.g. for MeshState::SetCommitHookForTesting).
  absl::StatusOr<std::shared_ptr<MeshState>> FindForTesting(const std::string& name) const {
    return Find(name);
  }
  const RequestLog& log() const { return log_; }

 private:
  MeshServiceImpl(MeshStore* store, const Options& options)
      : store_(store), options_(options), auth_(options.auth_token), log_(options.log) {}
  // A stored mesh: its descriptor as read at startup, and its state once
  // opened (state is null until then).
  struct MeshSlot {
    uint32_t id = 0;
    diamesh::v1::Mesh stored;
    absl::Status stored_error;  // the descriptor did not decode
    // Held while the mesh is loaded, so that it is loaded once; never
    // while mu is.
    absl::Mutex open_mu;
    // Held for microseconds: GetMesh and ListMeshes answer from stored
    // while a load is under way, not after it.
    absl::Mutex mu ABSL_ACQUIRED_AFTER(open_mu);
    std::shared_ptr<MeshState> state ABSL_GUARDED_BY(mu);
  };
  // The slot of a mesh name; NOT_FOUND (or INVALID_ARGUMENT for a bad name).
  absl::StatusOr<std::shared_ptr<MeshSlot>> FindSlot(const std::string& name) const;
  // The slot's state, opening the mesh first if need be (one opening at a
  // time per mesh; other meshes are not held up).
  std::shared_ptr<MeshState> Open(MeshSlot& slot) const;
  // FindSlot, then Open; marks the mesh as used now.
  absl::StatusOr<std::shared_ptr<MeshState>> Find(const std::string& name) const;
  // Called after every request: while the open meshes hold more than
  // cache_bytes, evicts the least recently used ones (MeshState::Evict;
  // skipped while a writer holds one), never the most recently used one,
  // and gives the freed memory back to the system (also after an upload's
  // build). The budget is therefore
  // exceeded only by that one mesh.
  void KeepWithinBudget() const;
  std::vector<std::shared_ptr<MeshState>> OpenMeshes() const;

  // The mesh and extra fields of an RPC's log line.
  struct LogFields {
    std::string mesh;
    std::string extra;
  };
  // What every handler shares: checks the token, runs body (returning the
  // status) if it is good, and logs one line with fields() (called last).
  template <typename Body, typename Fields>
  grpc::Status Serve(const char* method, grpc::ServerContext* context, Body&& body, Fields&& fields);

  MeshStore* store_;
  Options options_;
  BearerAuth auth_;
  RequestLog log_;
  mutable absl::Mutex mu_;
  std::map<std::string, std::shared_ptr<MeshSlot>> meshes_ ABSL_GUARDED_BY(mu_);
  std::set<std::string> creating_ ABSL_GUARDED_BY(mu_);
  uint32_t next_id_ ABSL_GUARDED_BY(mu_) = 1;
  mutable std::atomic<uint64_t> ticks_{0};  // MeshState::Touch's clock
  mutable absl::Mutex budget_mu_;           // one KeepWithinBudget at a time
  mutable std::atomic<bool> trim_{false};   // malloc_trim at the next KeepWithinBudget
};

// absl::Status -> grpc::Status (same codes).
grpc::Status ToGrpc(const absl::Status& st);

}  // namespace diamesh::server

#endif  // DIAMESH_SERVER_MESH_SERVICE_H_
