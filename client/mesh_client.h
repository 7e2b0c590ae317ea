// A small C++ client library for the diamesh.v1.MeshService of diameshd
// (proto/diamesh/v1/mesh_service.proto), used by the diamesh CLI and the
// service tests.
//
// Every method maps the call's grpc::Status to an absl::Status with the same
// code and message. Per-request outcomes inside a Refine stream stay in the
// RefineResponse (RequestStatus); RequestStatusToAbsl converts them.
//
// A MeshClient is cheap to copy (it shares the channel and stubs) and safe
// to use from several threads at once; a RefineSession is one stream, for
// one writer thread and one reader thread.
#ifndef DIAMESH_CLIENT_MESH_CLIENT_H_
#define DIAMESH_CLIENT_MESH_CLIENT_H_

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/encoding/diamond_encoding.h"
#include "core/grid/cube_mesh.h"
#include "core/grid/simplex_mesh.h"
#include "diamesh/v1/mesh_service.grpc.pb.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "grpcpp/grpcpp.h"

namespace diamesh::client {

namespace v1 = ::diamesh::v1;

struct ClientOptions {
  // PEM root certificates for TLS; empty: an insecure (plaintext) channel.
  std::string tls_root_cert_file;
  // When set, every call carries "authorization: Bearer <token>".
  std::optional<std::string> auth_token;
  // The deadline of each unary call (CreateMesh, GetMesh, ListMeshes,
  // DeleteMesh, Stats, Health), counted from its start; zero: none.
  std::chrono::milliseconds deadline{0};
  // The deadline of each whole stream (UploadCubes, UploadVolume, Refine,
  // Extract); zero: none.
  std::chrono::milliseconds stream_deadline{0};
  // The largest message the client accepts; <= 0: no limit.
  int max_receive_message_bytes = -1;
  // When > 0: the longest wait between reconnection attempts (and the
  // first one) in milliseconds, instead of gRPC's backoff (1 s growing to
  // 120 s); for clients that wait for a server to come up.
  int max_reconnect_backoff_ms = 0;
};

// Called as work proceeds: done so far, and the total (0 when unknown).
using ProgressFn = std::function<void(uint64_t done, uint64_t total)>;

// The same code and message.
absl::Status GrpcToAbsl(const grpc::Status& status);
// A RequestStatus of a RefineResponse as an absl::Status (code 0 is OK; an
// unknown code becomes UNKNOWN).
absl::Status RequestStatusToAbsl(const v1::RequestStatus& status);

// An open Refine stream. Requests are answered in order, each by one or
// more messages (the last has `last` set); Read gives each answer whole.
class RefineSession {
 public:
  ~RefineSession();  // cancels the stream if it is still open
  RefineSession(const RefineSession&) = delete;
  RefineSession& operator=(const RefineSession&) = delete;

  // False when the stream is broken (Finish says why).
  bool Send(const v1::RefineRequest& request);
  // The next request's answer, its messages merged into one: the first
  // message's request_id, status, version and counts, the last's `last`,
  // and the removed and added simplices of all of them in order. Records
  // sent with DELTA_ENCODING_DIAMONDS are expanded by core's decoder into
  // removed and added coords (and the blocks cleared). False at the end of
  // the stream, when it broke, or on a malformed answer (then Finish gives
  // INTERNAL naming the fault, and the stream is cancelled).
  bool Read(v1::RefineResponse* response);
  // No more requests; the server then ends the stream after its answers.
  bool WritesDone();
  // After Read returned false: the stream's final status.
  absl::Status Finish();
  // Aborts the stream (from any thread).
  void Cancel();

 private:
  friend class MeshClient;
  RefineSession() = default;
  std::unique_ptr<grpc::ClientContext> context_;
  std::unique_ptr<grpc::ClientReaderWriter<v1::RefineRequest, v1::RefineResponse>> stream_;
  bool finished_ = false;
  absl::Status error_;  // a malformed answer, for Finish
  // Whether the server's answers may take several messages (its initial
  // metadata); unknown until the first message.
  std::optional<bool> chunked_;
};

// What ExtractToMesh may expect to receive (GetMesh's counts for a whole
// mesh at the current version); 0: unknown. A hint only: more or fewer
// arrive correctly, at the cost of growing or of unused capacity.
struct ExtractSizeHint {
  uint64_t simplices = 0;
};

// A mesh read by Extract as expanded simplices: what a renderer or a
// per-simplex computation takes, without the vertex numbering (a sort)
// that an indexed mesh costs.
struct ExtractedSimplices {
  int dim = 0, grid = 0;
  uint64_t version = 0;
  // d+1 packed points (PackPoint on grid) per simplex, positively oriented,
  // in the order of the chunks.
  std::vector<uint64_t> packed;
  size_t num_simplices() const { return dim ? packed.size() / (dim + 1) : 0; }
};

// A mesh read by Extract, indexed.
struct ExtractedRecords {
  DiamondRecords records;  // dim and grid 0 when nothing was in the box
  uint64_t version = 0;
};

struct ExtractedMesh {
  // Vertices deduplicated, in increasing order of their packed keys
  // (PackPoint); simplices in the order of the chunks and of the simplices
  // in each chunk, vertices in wire order. mesh.diamond_class and
  // mesh.level are filled when the simplices come from the diamond store
  // (as records, the default without values, or as vertices with labels),
  // empty for the explicit store.
  SimplexMesh mesh;
  uint64_t version = 0;
  // With ExtractRequest.with_values: one value per vertex of mesh (empty
  // when the server sent none).
  std::vector<float> vertex_values;
  uint64_t chunks = 0;           // response messages received
  uint64_t max_chunk_simplices = 0;  // the most simplices in one message
};

// ExtractToMesh over a transport of the caller's (the Python package runs
// the RPC through grpcio): the messages of one Extract answer, in the
// order the server sent them, go to Add, each checked as ExtractToMesh
// checks it, and Finish gives what ExtractToMesh would. Send the request
// RequestFor(request) returns.
class MeshAssembler {
 public:
  explicit MeshAssembler(const v1::ExtractRequest& request, const ExtractSizeHint& hint = {});
  ~MeshAssembler();
  MeshAssembler(const MeshAssembler&) = delete;
  MeshAssembler& operator=(const MeshAssembler&) = delete;

  // request with an unspecified vertex_encoding resolved as ExtractToMesh
  // resolves it (DIAMONDS, or PACKED with values or the explicit store).
  static v1::ExtractRequest RequestFor(const v1::ExtractRequest& request);
  // INTERNAL "malformed Extract response: ..." for a bad message; then
  // every later call returns that error.
  absl::Status Add(const v1::ExtractResponse& message);
  // The same from the message's serialized bytes.
  absl::Status AddSerialized(std::string_view bytes);
  // Once: afterwards Add and Finish return FAILED_PRECONDITION.
  absl::StatusOr<ExtractedMesh> Finish() &&;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class MeshClient {
 public:
  // [in] target: "HOST:PORT" (any gRPC target). Does not contact the
  // server. INVALID_ARGUMENT for an empty target or a token with control
  // characters; NOT_FOUND / FAILED_PRECONDITION when the root certificate
  // file cannot be read.
  static absl::StatusOr<MeshClient> Connect(const std::string& target,
                                            const ClientOptions& options = {});

  // A client on the same channel with this deadline for every call, unary
  // and streaming alike.
  MeshClient WithDeadline(std::chrono::milliseconds deadline) const;
  // A client on the same channel with another token (nullopt: none).
  MeshClient WithToken(std::optional<std::string> token) const;
  const ClientOptions& options() const { return options_; }

  absl::StatusOr<v1::Mesh> CreateMesh(const v1::CreateMeshRequest& request) const;
  absl::StatusOr<v1::Mesh> GetMesh(const std::string& name) const;
  absl::StatusOr<std::vector<v1::Mesh>> ListMeshes() const;
  absl::Status DeleteMesh(const std::string& name) const;

  // Streams cubes (d+1 values each: level, then positions) in messages of
  // at most cubes_per_chunk cubes (0: 65536), the name in the first. Asks
  // for the mesh first: INVALID_ARGUMENT "the cubes have dim 2; mesh 'm'
  // has dim 3" when the dimensions differ.
  absl::StatusOr<v1::UploadCubesResponse> UploadCubes(const std::string& name,
                                                      const CubeMesh& cubes,
                                                      size_t cubes_per_chunk = 0,
                                                      const ProgressFn& progress = {}) const;
  // Sends the messages exactly as given (tests: malformed chunks).
  absl::StatusOr<v1::UploadCubesResponse> UploadCubesMessages(
      const std::vector<v1::UploadCubesRequest>& messages) const;

  // Streams a volume: dims (d values, x first) and padding in the first
  // message, samples (x fastest) in messages of at most samples_per_chunk
  // (0: 1 << 20).
  absl::StatusOr<v1::UploadVolumeResponse> UploadVolume(
      const std::string& name, const std::vector<int64_t>& dims,
      const std::vector<float>& samples, v1::Padding padding = v1::PADDING_CLAMP,
      size_t samples_per_chunk = 0, const ProgressFn& progress = {}) const;
  absl::StatusOr<v1::UploadVolumeResponse> UploadVolumeMessages(
      const std::vector<v1::UploadVolumeRequest>& messages) const;

  // Opens a Refine stream.
  std::unique_ptr<RefineSession> Refine() const;
  // Sends every request on one stream (from a writer thread, reading the
  // responses meanwhile) and returns the responses in order. An error when
  // the stream itself fails, or ends with fewer responses than requests.
  absl::StatusOr<std::vector<v1::RefineResponse>> RefineAll(
      const std::vector<v1::RefineRequest>& requests) const;

  // Calls on_chunk for each response message; a non-OK return cancels the
  // call and is returned. Returns the version read.
  absl::StatusOr<uint64_t> Extract(
      const v1::ExtractRequest& request,
      const std::function<absl::Status(const v1::ExtractResponse&)>& on_chunk) const;
  // Extract into an indexed mesh, in time and memory linear in its size:
  // the arrays are sized once from the hint and grow geometrically beyond
  // it. progress: simplices so far, total (hint.simplices, 0 when unknown).
  // INTERNAL for a malformed response (inconsistent dim or grid,
  // coordinates out of range, wrong lengths). An unspecified
  // vertex_encoding is sent as PACKED; either is read.
  absl::StatusOr<ExtractedMesh> ExtractToMesh(const v1::ExtractRequest& request,
                                              const ProgressFn& progress = {},
                                              const ExtractSizeHint& hint = {}) const;

  // Extract into expanded simplices, not indexed (ExtractedSimplices): the
  // records decoded straight into one array, at the decoder's speed.
  // INVALID_ARGUMENT with with_values (ExtractToMesh gives values);
  // otherwise as ExtractToMesh.
  absl::StatusOr<ExtractedSimplices> ExtractSimplices(const v1::ExtractRequest& request,
                                                      const ProgressFn& progress = {},
                                                      const ExtractSizeHint& hint = {}) const;
  // Extract as the diamond records themselves (VERTEX_ENCODING_DIAMONDS),
  // in key order, ready for a .diamonds file. INVALID_ARGUMENT with
  // with_values or the explicit source; a server that cannot send records
  // answers INVALID_ARGUMENT "vertex_encoding ...".
  absl::StatusOr<ExtractedRecords> ExtractRecords(v1::ExtractRequest request,
                                                  const ProgressFn& progress = {},
                                                  const ExtractSizeHint& hint = {}) const;
  absl::StatusOr<v1::StatsResponse> Stats(const std::string& name) const;
  absl::StatusOr<v1::StatsResponse> Stats(const v1::StatsRequest& request) const;

  // grpc.health.v1.Health/Check of service ("" : the server as a whole).
  absl::StatusOr<grpc::health::v1::HealthCheckResponse::ServingStatus> Health(
      const std::string& service = "") const;

 private:
  MeshClient() = default;
  // A context with the deadline of a unary call, or of a stream.
  std::unique_ptr<grpc::ClientContext> NewContext(bool stream = false) const;

  ClientOptions options_;
  std::shared_ptr<grpc::Channel> channel_;
  std::shared_ptr<v1::MeshService::Stub> stub_;
  std::shared_ptr<grpc::health::v1::Health::Stub> health_stub_;
};

// "SERVING", "NOT_SERVING", ...
std::string ServingStatusName(grpc::health::v1::HealthCheckResponse::ServingStatus s);

// A CreateMeshRequest with its required fields, and the synthetic field
// synthetic_field ("sphere", ...) when not empty; no field otherwise.
v1::CreateMeshRequest CreateMeshRequestOf(const std::string& name, int dim, int max_level,
                                          v1::MeshKind kind, v1::StorageForm storage,
                                          const std::string& synthetic_field = "");

}  // namespace diamesh::client

#endif  // DIAMESH_CLIENT_MESH_CLIENT_H_
