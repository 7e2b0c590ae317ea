#include "client/mesh_client.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <thread>
#include <utility>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "client/record_block.h"
#include "core/encoding/diamond_encoding.h"
#include "core/grid/hypercube.h"
#include "core/util/coding.h"

namespace diamesh::client {
namespace {

using HealthStatus = grpc::health::v1::HealthCheckResponse::ServingStatus;

absl::StatusOr<std::string> ReadWholeFile(const std::string& path) {
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int err = errno;
    return absl::NotFoundError(absl::StrCat("cannot open '", path, "': ",
                                            err ? std::strerror(err) : "unknown error"));
  }
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return absl::DataLossError(absl::StrCat("cannot read '", path, "'"));
  return bytes;
}

}  // namespace

absl::Status GrpcToAbsl(const grpc::Status& status) {
  if (status.ok()) return absl::OkStatus();
  return absl::Status(static_cast<absl::StatusCode>(status.error_code()),
                      status.error_message());
}

absl::Status RequestStatusToAbsl(const v1::RequestStatus& status) {
  if (status.code() == 0) return absl::OkStatus();
  const int code = status.code();
  const absl::StatusCode c = (code > 0 && code <= 16) ? static_cast<absl::StatusCode>(code)
                                                      : absl::StatusCode::kUnknown;
  return absl::Status(c, status.message());
}

std::string ServingStatusName(HealthStatus s) {
  return grpc::health::v1::HealthCheckResponse::ServingStatus_Name(s);
}

// ---------------------------------------------------------------- sessions

RefineSession::~RefineSession() {
  if (stream_ && !finished_) {
    context_->TryCancel();
    v1::RefineResponse ignored;
    while (stream_->Read(&ignored)) {
    }
    stream_->Finish().ok();
  }
}

bool RefineSession::Send(const v1::RefineRequest& request) { return stream_->Write(request); }

namespace {

// Appends a block's records, expanded, to s as coords.
absl::Status AppendBlock(const v1::DiamondRecordBlock& b, v1::Simplices* s) {
  if (b.count() == 0) {
    if (s->dim() == 0) {
      s->set_dim(b.dim());
      s->set_grid(b.grid());
    }
    return absl::OkStatus();
  }
  DiamondRecords records;
  if (absl::Status st = DecodeRecordBlock(b, &records); !st.ok()) return st;
  if (s->dim() != 0 && (s->dim() != records.dim || s->grid() != records.grid)) {
    return absl::InvalidArgumentError("blocks of different dim or grid");
  }
  s->set_dim(records.dim);
  s->set_grid(records.grid);
  const int d = records.dim;
  std::vector<uint64_t> buf;
  s->mutable_coords()->Reserve(
      static_cast<int>(s->coords_size() + CountSimplices(records, 0, records.size()) * (d + 1) * d));
  return ExpandRecords(records, buf, [&](const uint64_t* pts, size_t n) {
    for (size_t v = 0; v < n * (d + 1); ++v) {
      const Point p = UnpackPoint(d, pts[v]);
      for (int k = 0; k < d; ++k) s->add_coords(p[k]);
    }
    return absl::OkStatus();
  });
}

}  // namespace

bool RefineSession::Read(v1::RefineResponse* response) {
  response->Clear();
  v1::RefineResponse message;
  for (bool first = true;; first = false) {
    if (!stream_->Read(&message)) return false;
    if (!chunked_) {
      // Known once the first message is in; a server without it answers
      // each request with one message.
      const auto& md = context_->GetServerInitialMetadata();
      auto it = md.find("diamesh-refine-answers");
      chunked_ = it != md.end() && it->second == "chunked";
    }
    if (!*chunked_) {
      response->Swap(&message);
      response->set_last(true);
      return true;
    }
    absl::Status st;
    if (!first && message.request_id() != response->request_id()) {
      st = absl::InvalidArgumentError(absl::StrCat("request_id ", message.request_id(),
                                                   " inside the answer to ",
                                                   response->request_id()));
    }
    v1::DiamondRecordBlock removed, added;
    removed.Swap(message.mutable_removed_diamonds());
    added.Swap(message.mutable_added_diamonds());
    message.clear_removed_diamonds();
    message.clear_added_diamonds();
    if (st.ok()) {
      if (first) {
        response->Swap(&message);
      } else {
        response->MergeFrom(message);
      }
      st = AppendBlock(removed, response->mutable_removed());
    }
    if (st.ok()) st = AppendBlock(added, response->mutable_added());
    if (!st.ok()) {
      error_ = absl::InternalError(absl::StrCat("malformed Refine answer: ", st.message()));
      context_->TryCancel();
      return false;
    }
    if (response->last()) return true;
  }
}

bool RefineSession::WritesDone() { return stream_->WritesDone(); }

absl::Status RefineSession::Finish() {
  finished_ = true;
  absl::Status st = GrpcToAbsl(stream_->Finish());
  return error_.ok() ? st : error_;
}

void RefineSession::Cancel() { context_->TryCancel(); }

// ------------------------------------------------------------------ client

absl::StatusOr<MeshClient> MeshClient::Connect(const std::string& target,
                                               const ClientOptions& options) {
  if (target.empty()) return absl::InvalidArgumentError("the server address is empty");
  if (options.auth_token) {
    if (options.auth_token->empty()) return absl::InvalidArgumentError("the token is empty");
    for (unsigned char c : *options.auth_token) {
      if (c < 0x20 || c == 0x7f) {
        return absl::InvalidArgumentError("the token contains control characters");
      }
    }
  }
  std::shared_ptr<grpc::ChannelCredentials> creds;
  if (!options.tls_root_cert_file.empty()) {
    absl::StatusOr<std::string> pem = ReadWholeFile(options.tls_root_cert_file);
    if (!pem.ok()) return pem.status();
    if (pem->find("-----BEGIN CERTIFICATE-----") == std::string::npos) {
      return absl::InvalidArgumentError(
          absl::StrCat("'", options.tls_root_cert_file,
                       "' holds no PEM certificate ('-----BEGIN CERTIFICATE-----')"));
    }
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = *pem;
    creds = grpc::SslCredentials(ssl);
  } else {
    creds = grpc::InsecureChannelCredentials();
  }
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(options.max_receive_message_bytes > 0
                                    ? options.max_receive_message_bytes
                                    : -1);
  args.SetMaxSendMessageSize(-1);
  if (options.max_reconnect_backoff_ms > 0) {
    const int ms = options.max_reconnect_backoff_ms;
    args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, std::min(ms, 100));
    // Not GRPC_ARG_MIN_RECONNECT_BACKOFF_MS: it is also the connection
    // timeout, which must stay generous on a loaded machine.
    args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, ms);
  }
  MeshClient c;
  c.options_ = options;
  c.channel_ = grpc::CreateCustomChannel(target, creds, args);
  c.stub_ = v1::MeshService::NewStub(c.channel_);
  c.health_stub_ = grpc::health::v1::Health::NewStub(c.channel_);
  return c;
}

MeshClient MeshClient::WithDeadline(std::chrono::milliseconds deadline) const {
  MeshClient c = *this;
  c.options_.deadline = deadline;
  c.options_.stream_deadline = deadline;
  return c;
}

MeshClient MeshClient::WithToken(std::optional<std::string> token) const {
  MeshClient c = *this;
  c.options_.auth_token = std::move(token);
  return c;
}

std::unique_ptr<grpc::ClientContext> MeshClient::NewContext(bool stream) const {
  auto ctx = std::make_unique<grpc::ClientContext>();
  const std::chrono::milliseconds deadline = stream ? options_.stream_deadline : options_.deadline;
  if (deadline.count() > 0) ctx->set_deadline(std::chrono::system_clock::now() + deadline);
  if (options_.auth_token) ctx->AddMetadata("authorization", "Bearer " + *options_.auth_token);
  return ctx;
}

absl::StatusOr<v1::Mesh> MeshClient::CreateMesh(const v1::CreateMeshRequest& request) const {
  auto ctx = NewContext();
  v1::Mesh mesh;
  if (grpc::Status st = stub_->CreateMesh(ctx.get(), request, &mesh); !st.ok()) {
    return GrpcToAbsl(st);
  }
  return mesh;
}

absl::StatusOr<v1::Mesh> MeshClient::GetMesh(const std::string& name) const {
  auto ctx = NewContext();
  v1::GetMeshRequest request;
  request.set_name(name);
  v1::Mesh mesh;
  if (grpc::Status st = stub_->GetMesh(ctx.get(), request, &mesh); !st.ok()) {
    return GrpcToAbsl(st);
  }
  return mesh;
}

absl::StatusOr<std::vector<v1::Mesh>> MeshClient::ListMeshes() const {
  auto ctx = NewContext();
  v1::ListMeshesResponse response;
  if (grpc::Status st = stub_->ListMeshes(ctx.get(), v1::ListMeshesRequest(), &response);
      !st.ok()) {
    return GrpcToAbsl(st);
  }
  return std::vector<v1::Mesh>(response.meshes().begin(), response.meshes().end());
}

absl::Status MeshClient::DeleteMesh(const std::string& name) const {
  auto ctx = NewContext();
  v1::DeleteMeshRequest request;
  request.set_name(name);
  v1::DeleteMeshResponse response;
  return GrpcToAbsl(stub_->DeleteMesh(ctx.get(), request, &response));
}

absl::StatusOr<v1::UploadCubesResponse> MeshClient::UploadCubes(
    const std::string& name, const CubeMesh& cubes, size_t cubes_per_chunk,
    const ProgressFn& progress) const {
  if (cubes_per_chunk == 0) cubes_per_chunk = 65536;
  const int d = cubes.dim;
  if (!IsSupportedDim(d)) {
    return absl::InvalidArgumentError(absl::StrCat("the cubes have dimension ", d));
  }
  // The stream's messages carry no dimension: a mesh of another one would
  // read them as a different number of cubes. Say so first.
  absl::StatusOr<v1::Mesh> mesh = GetMesh(name);
  if (!mesh.ok()) return mesh.status();
  if (mesh->dim() != d) {
    return absl::InvalidArgumentError(absl::StrCat("the cubes have dim ", d, "; mesh '", name,
                                                   "' has dim ", mesh->dim()));
  }
  auto ctx = NewContext(/*stream=*/true);
  v1::UploadCubesResponse response;
  std::unique_ptr<grpc::ClientWriter<v1::UploadCubesRequest>> writer =
      stub_->UploadCubes(ctx.get(), &response);
  const size_t n = cubes.cubes.size();
  size_t next = 0;
  bool first = true;
  while (first || next < n) {
    v1::UploadCubesRequest msg;
    if (first) msg.set_name(name);
    first = false;
    const size_t end = std::min(n, next + cubes_per_chunk);
    msg.mutable_cubes()->Reserve(static_cast<int>((end - next) * (d + 1)));
    for (; next < end; ++next) {
      const Cube& c = cubes.cubes[next];
      msg.add_cubes(static_cast<uint32_t>(c.level));
      for (int k = 0; k < d; ++k) msg.add_cubes(c.pos[k]);
    }
    if (!writer->Write(msg)) break;  // the server ended the call: Finish says why
    if (progress) progress(next, n);
  }
  writer->WritesDone();
  if (grpc::Status st = writer->Finish(); !st.ok()) return GrpcToAbsl(st);
  return response;
}

absl::StatusOr<v1::UploadCubesResponse> MeshClient::UploadCubesMessages(
    const std::vector<v1::UploadCubesRequest>& messages) const {
  auto ctx = NewContext(/*stream=*/true);
  v1::UploadCubesResponse response;
  std::unique_ptr<grpc::ClientWriter<v1::UploadCubesRequest>> writer =
      stub_->UploadCubes(ctx.get(), &response);
  for (const v1::UploadCubesRequest& m : messages) {
    if (!writer->Write(m)) break;
  }
  writer->WritesDone();
  if (grpc::Status st = writer->Finish(); !st.ok()) return GrpcToAbsl(st);
  return response;
}

absl::StatusOr<v1::UploadVolumeResponse> MeshClient::UploadVolume(
    const std::string& name, const std::vector<int64_t>& dims,
    const std::vector<float>& samples, v1::Padding padding, size_t samples_per_chunk,
    const ProgressFn& progress) const {
  if (samples_per_chunk == 0) samples_per_chunk = size_t{1} << 20;
  auto ctx = NewContext(/*stream=*/true);
  v1::UploadVolumeResponse response;
  std::unique_ptr<grpc::ClientWriter<v1::UploadVolumeRequest>> writer =
      stub_->UploadVolume(ctx.get(), &response);
  const size_t n = samples.size();
  size_t next = 0;
  bool first = true;
  while (first || next < n) {
    v1::UploadVolumeRequest msg;
    if (first) {
      msg.set_name(name);
      for (int64_t v : dims) msg.add_dims(v);
      msg.set_padding(padding);
    }
    first = false;
    const size_t end = std::min(n, next + samples_per_chunk);
    msg.mutable_samples()->Add(samples.begin() + next, samples.begin() + end);
    next = end;
    if (!writer->Write(msg)) break;
    if (progress) progress(next, n);
  }
  writer->WritesDone();
  if (grpc::Status st = writer->Finish(); !st.ok()) return GrpcToAbsl(st);
  return response;
}

absl::StatusOr<v1::UploadVolumeResponse> MeshClient::UploadVolumeMessages(
    const std::vector<v1::UploadVolumeRequest>& messages) const {
  auto ctx = NewContext(/*stream=*/true);
  v1::UploadVolumeResponse response;
  std::unique_ptr<grpc::ClientWriter<v1::UploadVolumeRequest>> writer =
      stub_->UploadVolume(ctx.get(), &response);
  for (const v1::UploadVolumeRequest& m : messages) {
    if (!writer->Write(m)) break;
  }
  writer->WritesDone();
  if (grpc::Status st = writer->Finish(); !st.ok()) return GrpcToAbsl(st);
  return response;
}

std::unique_ptr<RefineSession> MeshClient::Refine() const {
  std::unique_ptr<RefineSession> s(new RefineSession());
  s->context_ = NewContext(/*stream=*/true);
  s->stream_ = stub_->Refine(s->context_.get());
  return s;
}

absl::StatusOr<std::vector<v1::RefineResponse>> MeshClient::RefineAll(
    const std::vector<v1::RefineRequest>& requests) const {
  std::unique_ptr<RefineSession> session = Refine();
  std::thread writer([&] {
    for (const v1::RefineRequest& r : requests) {
      if (!session->Send(r)) return;
    }
    session->WritesDone();
  });
  std::vector<v1::RefineResponse> responses;
  responses.reserve(requests.size());
  v1::RefineResponse response;
  while (session->Read(&response)) responses.push_back(std::move(response));
  // Read failed: the stream is over, so the writer is not blocked for long.
  writer.join();
  if (absl::Status st = session->Finish(); !st.ok()) return st;
  if (responses.size() != requests.size()) {
    return absl::InternalError(absl::StrCat("the Refine stream ended with ", responses.size(),
                                            " responses for ", requests.size(),
                                            " requests"));
  }
  return responses;
}

absl::StatusOr<uint64_t> MeshClient::Extract(
    const v1::ExtractRequest& request,
    const std::function<absl::Status(const v1::ExtractResponse&)>& on_chunk) const {
  auto ctx = NewContext(/*stream=*/true);
  std::unique_ptr<grpc::ClientReader<v1::ExtractResponse>> reader =
      stub_->Extract(ctx.get(), request);
  v1::ExtractResponse chunk;
  uint64_t version = 0;
  absl::Status callback_status;
  while (reader->Read(&chunk)) {
    version = chunk.version();
    callback_status = on_chunk(chunk);
    if (!callback_status.ok()) {
      ctx->TryCancel();
      while (reader->Read(&chunk)) {
      }
      break;
    }
  }
  grpc::Status st = reader->Finish();
  if (!callback_status.ok()) return callback_status;
  if (!st.ok()) return GrpcToAbsl(st);
  return version;
}

namespace {

// Where ReadExtraction puts an extraction's simplices: their corners, d+1
// packed points (PackPoint on grid) per simplex, in wire order.
class CornerSink {
 public:
  virtual ~CornerSink() = default;
  // Once, at the first message that names them (checked), with the hint.
  virtual void Start(int d, int grid, uint64_t hint_simplices) = 0;
  // A block of records (DecodeRecordBlock checked its shape); the sink
  // expands it (ExpandRecords' checks).
  virtual absl::Status AddRecords(const DiamondRecords& block) = 0;
  // One corner of a simplices message (checked).
  virtual void Add(uint64_t key) = 0;
  // After a simplices message's corners: its n simplices' levels and
  // classes (checked), or both null when the message carried none.
  virtual void AddLabels(const uint8_t* /*levels*/, const uint8_t* /*classes*/, size_t /*n*/) {}
  virtual size_t corners() const = 0;
};

// The client's limit on the corners of one extraction.
constexpr size_t kMaxCorners = size_t{1} << 32;

// Checks the messages of one Extract answer, in order, and hands their
// corners to sink (and their values, if the server sends any, to
// corner_values). [out] version, chunks, max_chunk_simplices.
struct ExtractionChecker {
  template <typename... Parts>
  static absl::Status malformed(const Parts&... parts) {
    return absl::InternalError(absl::StrCat("malformed Extract response: ", parts...));
  }
  absl::Status counted(uint64_t n) {
    if (sink.corners() >= kMaxCorners) {
      return absl::ResourceExhaustedError(absl::StrCat(
          "the extraction has ", sink.corners(), " simplex corners; the client's limit is 2^32"));
    }
    *out_max_chunk = std::max<uint64_t>(*out_max_chunk, n);
    done += n;
    if (progress) progress(done, hint.simplices);
    return absl::OkStatus();
  }
  absl::Status start(int d, int g) {
    if (!IsSupportedDim(d)) return malformed("dim ", d);
    if (g < 1 || g > MaxGridLevel(d)) return malformed("grid ", g);
    if (dim == 0) {
      dim = d;
      grid = g;
      // Vertex ids are 32-bit: no hint beyond that is believed.
      sink.Start(d, g, std::min<uint64_t>(hint.simplices, kMaxCorners / (d + 1)));
      if (with_values && corner_values) {
        corner_values->reserve(std::min<uint64_t>(hint.simplices, kMaxCorners / (d + 1)) * (d + 1));
      }
    } else if (dim != d || grid != g) {
      return malformed("dim ", d, " grid ", g, " after dim ", dim, " grid ", grid);
    }
    return absl::OkStatus();
  }
  absl::Status add_records(const v1::DiamondRecordBlock& b) {
    if (b.count() == 0 && b.keys().empty() && b.masks().empty()) {
      return b.dim() == 0 ? absl::OkStatus() : start(b.dim(), b.grid());
    }
    if (absl::Status st = DecodeRecordBlock(b, &block); !st.ok()) return malformed(st.message());
    if (absl::Status st = start(block.dim, block.grid); !st.ok()) return st;
    if (absl::Status st = sink.AddRecords(block); !st.ok()) {
      return absl::IsInvalidArgument(st) ? malformed(st.message()) : st;
    }
    return counted(b.simplices());
  }
  absl::Status OnMessage(const v1::ExtractResponse& r) {
    const v1::Simplices& s = r.simplices();
    if (have_version && r.version() != *out_version) {
      return malformed("version ", r.version(), " after ", *out_version);
    }
    *out_version = r.version();
    have_version = true;
    ++*out_chunks;
    if (r.has_diamonds()) {
      if (r.has_simplices()) return malformed("both simplices and diamonds");
      return add_records(r.diamonds());
    }
    if (s.coords_size() == 0 && s.packed_vertices_size() == 0 && s.values_size() == 0 &&
        s.dim() == 0) {
      return absl::OkStatus();
    }
    if (absl::Status st = start(s.dim(), s.grid()); !st.ok()) return st;
    const int d = dim;
    const bool packed = s.packed_vertices_size() > 0;
    if (packed && s.coords_size() > 0) return malformed("both coords and packed_vertices");
    const int per = packed ? d + 1 : (d + 1) * d;
    const int have = packed ? s.packed_vertices_size() : s.coords_size();
    if (have % per != 0) {
      return malformed(have, packed ? " packed vertices" : " coordinates",
                       " is not a multiple of ", per);
    }
    const size_t n = have / per;
    if (s.values_size() != 0 && s.values_size() != static_cast<int>(n * (d + 1))) {
      return malformed(s.values_size(), " values for ", n, " simplices");
    }
    if (s.values_size() != 0 && !corner_values) return malformed("values that were not asked for");
    if (n > 0 && values_mode && *values_mode != (s.values_size() != 0)) {
      return malformed("chunks with and without values");
    }
    const bool labelled = !s.levels().empty() || !s.diamond_classes().empty();
    if (labelled) {
      if (s.levels().size() != n || s.diamond_classes().size() != n) {
        return malformed(s.levels().size(), " levels and ", s.diamond_classes().size(),
                         " diamond classes for ", n, " simplices");
      }
      for (size_t t = 0; t < n; ++t) {
        if (static_cast<uint8_t>(s.levels()[t]) >= grid ||
            static_cast<uint8_t>(s.diamond_classes()[t]) >= d) {
          return malformed("level ", int{static_cast<uint8_t>(s.levels()[t])}, " or class ",
                           int{static_cast<uint8_t>(s.diamond_classes()[t])}, " out of range");
        }
      }
    }
    const uint32_t side = uint32_t{1} << grid;
    const int bits = PointKeyBits(d);
    const uint64_t field = (uint64_t{1} << bits) - 1;
    const size_t verts = n * (d + 1);
    for (size_t v = 0; v < verts; ++v) {
      Point p{};
      uint64_t key = 0;
      if (packed) {
        key = s.packed_vertices(static_cast<int>(v));
        if (d * bits < 64 && (key >> (d * bits)) != 0) {
          return malformed("packed vertex ", key, " with bits above its coordinates");
        }
        for (int k = 0; k < d; ++k) p[k] = static_cast<uint32_t>((key >> (k * bits)) & field);
      } else {
        for (int k = 0; k < d; ++k) p[k] = s.coords(static_cast<int>(v * d + k));
      }
      for (int k = 0; k < d; ++k) {
        if (p[k] > side) return malformed("coordinate ", p[k], " beyond 2^grid");
      }
      if (!packed) key = PackPoint(d, p);
      sink.Add(key);
      if (s.values_size()) corner_values->push_back(s.values(static_cast<int>(v)));
    }
    if (labelled) {
      sink.AddLabels(reinterpret_cast<const uint8_t*>(s.levels().data()),
                     reinterpret_cast<const uint8_t*>(s.diamond_classes().data()), n);
    } else if (n > 0) {
      sink.AddLabels(nullptr, nullptr, n);
    }
    // (A mismatch with earlier chunks was refused above.)
    if (n > 0 && !values_mode) values_mode = s.values_size() != 0;
    return counted(n);
  }

  bool with_values;
  ProgressFn progress;
  ExtractSizeHint hint;
  CornerSink& sink;
  std::vector<float>* corner_values;
  uint64_t* out_version;
  uint64_t* out_chunks;
  uint64_t* out_max_chunk;
  int dim = 0, grid = 0;
  bool have_version = false;
  std::optional<bool> values_mode;  // whether chunks carry values
  uint64_t done = 0;
  DiamondRecords block;
};

// The request an unspecified vertex_encoding resolves to: DIAMONDS, or
// PACKED with values or from the explicit store.
v1::ExtractRequest WithDefaultEncoding(const v1::ExtractRequest& request) {
  // The diamond records unless the caller chose or needs values: about 0.5
  // bytes per simplex on the wire, expanded here by core's decoder. Packed
  // vertices otherwise: no per-coordinate work.
  v1::ExtractRequest req = request;
  if (req.vertex_encoding() == v1::VERTEX_ENCODING_UNSPECIFIED) {
    req.set_vertex_encoding(req.with_values() || req.source() == v1::EXTRACT_SOURCE_EXPLICIT
                                ? v1::VERTEX_ENCODING_PACKED
                                : v1::VERTEX_ENCODING_DIAMONDS);
  }
  return req;
}

// Runs Extract on client through an ExtractionChecker.
// [in] request: an unspecified vertex_encoding becomes WithDefaultEncoding's,
// or PACKED for a server that predates DIAMONDS (it refuses them); one that
// predates PACKED answers with coords, read as well.
absl::Status ReadExtraction(const MeshClient& client, const v1::ExtractRequest& request,
                            const ProgressFn& progress, const ExtractSizeHint& hint,
                            CornerSink& sink, std::vector<float>* corner_values,
                            uint64_t* out_version, uint64_t* out_chunks,
                            uint64_t* out_max_chunk) {
  const bool chosen = request.vertex_encoding() != v1::VERTEX_ENCODING_UNSPECIFIED;
  v1::ExtractRequest req = WithDefaultEncoding(request);
  ExtractionChecker checker{req.with_values(), progress, hint, sink, corner_values,
                            out_version, out_chunks, out_max_chunk};
  auto on_chunk = [&](const v1::ExtractResponse& r) { return checker.OnMessage(r); };
  absl::StatusOr<uint64_t> version = client.Extract(req, on_chunk);
  if (!chosen && req.vertex_encoding() == v1::VERTEX_ENCODING_DIAMONDS && *out_chunks == 0 &&
      absl::IsInvalidArgument(version.status()) &&
      absl::StartsWith(version.status().message(), "vertex_encoding")) {
    req.set_vertex_encoding(v1::VERTEX_ENCODING_PACKED);
    version = client.Extract(req, on_chunk);
  }
  return version.status();
}

// Numbers the corners as the decoder numbers them (ExpandedIndexer: a sort
// at the end): a hash map of the vertices missed the cache on most probes
// once the mesh outgrew it.
class IndexingSink : public CornerSink {
 public:
  void Start(int d, int grid, uint64_t hint_simplices) override {
    indexer.emplace(d, grid, hint_simplices * (d + 1));
  }
  absl::Status AddRecords(const DiamondRecords& block) override {
    const int d = block.dim;
    // The decoder gives each simplex its diamond's class and level as it
    // expands it.
    return ExpandRecords(
        block, decoded_,
        [&](const uint64_t* pts, size_t n) {
          for (size_t v = 0; v < n * (d + 1); ++v) indexer->Add(pts[v]);
          return absl::OkStatus();
        },
        &labels);
  }
  void Add(uint64_t key) override { indexer->Add(key); }
  void AddLabels(const uint8_t* levels, const uint8_t* classes, size_t n) override {
    if (!levels) {
      without_labels = true;
      return;
    }
    labels.level.insert(labels.level.end(), levels, levels + n);
    labels.diamond_class.insert(labels.diamond_class.end(), classes, classes + n);
  }
  size_t corners() const override { return indexer ? indexer->size() : 0; }

  std::optional<ExpandedIndexer> indexer;
  // Per simplex, when every simplex came labelled: in records, or as
  // vertices expanded from records.
  SimplexLabels labels;
  bool without_labels = false;

 private:
  std::vector<uint64_t> decoded_;
};

// Keeps the corners as they come, records decoded straight into the array.
class ExpandingSink : public CornerSink {
 public:
  explicit ExpandingSink(ExtractedSimplices* out) : out_(out) {}
  void Start(int d, int grid, uint64_t hint_simplices) override {
    out_->dim = d;
    out_->grid = grid;
    // Once, from the hint: an exact reserve per message would copy the
    // array again for every message (quadratic in the mesh's size).
    out_->packed.reserve(hint_simplices * (d + 1));
  }
  absl::Status AddRecords(const DiamondRecords& block) override {
    // The limit before the array grows (a block states its count).
    const uint64_t n = static_cast<uint64_t>(CountSimplices(block, 0, block.size()));
    if (out_->packed.size() + n * (block.dim + 1) > kMaxCorners) {
      return absl::ResourceExhaustedError(
          absl::StrCat("the extraction has more than 2^32 simplex corners, the client's limit"));
    }
    return ExpandRecordsInto(block, out_->packed);
  }
  void Add(uint64_t key) override { out_->packed.push_back(key); }
  size_t corners() const override { return out_->packed.size(); }

 private:
  ExtractedSimplices* out_;
};

// Keeps the records as they come (a server that sends vertices instead is
// noted, and the extraction refused).
class RecordSink : public CornerSink {
 public:
  explicit RecordSink(ExtractedRecords* out) : out_(out) {}
  void Start(int d, int grid, uint64_t) override {
    out_->records.dim = d;
    out_->records.grid = grid;
  }
  absl::Status AddRecords(const DiamondRecords& block) override {
    DiamondRecords& r = out_->records;
    if (!block.keys.empty() && !r.keys.empty() && block.keys.front() <= r.keys.back()) {
      return absl::InvalidArgumentError("records out of key order");
    }
    r.keys.insert(r.keys.end(), block.keys.begin(), block.keys.end());
    r.masks.insert(r.masks.end(), block.masks.begin(), block.masks.end());
    corners_ += static_cast<size_t>(CountSimplices(block, 0, block.size())) * (block.dim + 1);
    return absl::OkStatus();
  }
  void Add(uint64_t) override {
    got_vertices = true;
    ++corners_;
  }
  size_t corners() const override { return corners_; }
  bool got_vertices = false;

 private:
  ExtractedRecords* out_;
  size_t corners_ = 0;
};

}  // namespace

absl::StatusOr<ExtractedRecords> MeshClient::ExtractRecords(v1::ExtractRequest request,
                                                            const ProgressFn& progress,
                                                            const ExtractSizeHint& hint) const {
  if (request.with_values() || request.source() == v1::EXTRACT_SOURCE_EXPLICIT) {
    return absl::InvalidArgumentError(
        "ExtractRecords: diamond records come from the diamond store, without values");
  }
  request.set_vertex_encoding(v1::VERTEX_ENCODING_DIAMONDS);
  ExtractedRecords out;
  RecordSink sink(&out);
  uint64_t chunks = 0, max_chunk = 0;
  if (absl::Status st = ReadExtraction(*this, request, progress, hint, sink, nullptr, &out.version,
                                       &chunks, &max_chunk);
      !st.ok()) {
    return st;
  }
  if (sink.got_vertices) {
    return absl::InternalError("malformed Extract response: vertices where records were asked for");
  }
  return out;
}

namespace {

// ExtractToMesh's result once every message is in: the indexed mesh, its
// cell data when every simplex came labelled, and values per vertex.
absl::Status FinishMesh(IndexingSink& sink, const std::vector<float>& corner_values,
                        ExtractedMesh& out) {
  if (!sink.indexer) return absl::OkStatus();
  absl::StatusOr<SimplexMesh> indexed = std::move(*sink.indexer).Finish();
  if (!indexed.ok()) return indexed.status();
  out.mesh = *std::move(indexed);
  if (!sink.without_labels && sink.labels.level.size() == out.mesh.num_simplices()) {
    out.mesh.diamond_class = std::move(sink.labels.diamond_class);
    out.mesh.level = std::move(sink.labels.level);
  }
  if (!corner_values.empty()) {
    out.vertex_values.assign(out.mesh.num_vertices(), 0.0f);
    for (size_t i = 0; i < corner_values.size(); ++i) {
      out.vertex_values[out.mesh.simplices[i]] = corner_values[i];
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<ExtractedMesh> MeshClient::ExtractToMesh(const v1::ExtractRequest& request,
                                                        const ProgressFn& progress,
                                                        const ExtractSizeHint& hint) const {
  ExtractedMesh out;
  IndexingSink sink;
  std::vector<float> corner_values;  // per corner, when values are asked for
  if (absl::Status st = ReadExtraction(*this, request, progress, hint, sink, &corner_values,
                                       &out.version, &out.chunks, &out.max_chunk_simplices);
      !st.ok()) {
    return st;
  }
  if (absl::Status st = FinishMesh(sink, corner_values, out); !st.ok()) return st;
  return out;
}

struct MeshAssembler::Impl {
  Impl(const v1::ExtractRequest& request, const ExtractSizeHint& hint)
      : checker{WithDefaultEncoding(request).with_values(), {}, hint, sink, &corner_values,
                &out.version, &out.chunks, &out.max_chunk_simplices} {}
  IndexingSink sink;
  std::vector<float> corner_values;
  ExtractedMesh out;
  ExtractionChecker checker;  // after what it points to
  absl::Status error;
};

MeshAssembler::MeshAssembler(const v1::ExtractRequest& request, const ExtractSizeHint& hint)
    : impl_(std::make_unique<Impl>(request, hint)) {}

MeshAssembler::~MeshAssembler() = default;

v1::ExtractRequest MeshAssembler::RequestFor(const v1::ExtractRequest& request) {
  return WithDefaultEncoding(request);
}

absl::Status MeshAssembler::Add(const v1::ExtractResponse& message) {
  if (impl_->error.ok()) impl_->error = impl_->checker.OnMessage(message);
  return impl_->error;
}

absl::Status MeshAssembler::AddSerialized(std::string_view bytes) {
  v1::ExtractResponse message;
  if (!message.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
    if (impl_->error.ok()) {
      impl_->error = absl::InternalError("malformed Extract response: not an ExtractResponse");
    }
    return impl_->error;
  }
  return Add(message);
}

absl::StatusOr<ExtractedMesh> MeshAssembler::Finish() && {
  if (!impl_->error.ok()) return impl_->error;
  // Whatever happens, the assembler is spent: its sink has been consumed.
  absl::Status st = FinishMesh(impl_->sink, impl_->corner_values, impl_->out);
  impl_->error = absl::FailedPreconditionError("MeshAssembler: Finish was called already");
  if (!st.ok()) return st;
  return std::move(impl_->out);
}

absl::StatusOr<ExtractedSimplices> MeshClient::ExtractSimplices(const v1::ExtractRequest& request,
                                                                const ProgressFn& progress,
                                                                const ExtractSizeHint& hint) const {
  if (request.with_values()) {
    return absl::InvalidArgumentError(
        "with_values: ExtractSimplices gives no values; ExtractToMesh gives them per vertex");
  }
  ExtractedSimplices out;
  ExpandingSink sink(&out);
  uint64_t chunks = 0, max_chunk = 0;
  if (absl::Status st = ReadExtraction(*this, request, progress, hint, sink, nullptr, &out.version,
                                       &chunks, &max_chunk);
      !st.ok()) {
    return st;
  }
  return out;
}

absl::StatusOr<v1::StatsResponse> MeshClient::Stats(const std::string& name) const {
  v1::StatsRequest request;
  request.set_name(name);
  return Stats(request);
}

absl::StatusOr<v1::StatsResponse> MeshClient::Stats(const v1::StatsRequest& request) const {
  auto ctx = NewContext();
  v1::StatsResponse response;
  if (grpc::Status st = stub_->Stats(ctx.get(), request, &response); !st.ok()) {
    return GrpcToAbsl(st);
  }
  return response;
}

absl::StatusOr<HealthStatus> MeshClient::Health(const std::string& service) const {
  auto ctx = NewContext();
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  grpc::health::v1::HealthCheckResponse response;
  if (grpc::Status st = health_stub_->Check(ctx.get(), request, &response); !st.ok()) {
    return GrpcToAbsl(st);
  }
  return response.status();
}

v1::CreateMeshRequest CreateMeshRequestOf(const std::string& name, int dim, int max_level,
                                          v1::MeshKind kind, v1::StorageForm storage,
                                          const std::string& synthetic_field) {
  v1::CreateMeshRequest r;
  r.set_name(name);
  r.set_dim(dim);
  r.set_max_level(max_level);
  r.set_kind(kind);
  r.set_storage(storage);
  if (!synthetic_field.empty()) r.mutable_field()->mutable_synthetic()->set_kind(synthetic_field);
  return r;
}

}  // namespace diamesh::client
