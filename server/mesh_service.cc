#include "server/mesh_service.h"

#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/cubes/size_estimate.h"
#include "core/field/grid_sampling.h"
#include "core/field/scalar_field.h"
#include "core/grid/hypercube.h"
#include "store/storage_keys.h"

namespace diamesh::server {

namespace v1 = diamesh::v1;
using Clock = std::chrono::steady_clock;

grpc::Status ToGrpc(const absl::Status& st) {
  if (st.ok()) return grpc::Status::OK;
  return grpc::Status(static_cast<grpc::StatusCode>(st.code()), std::string(st.message()));
}

namespace {

// INVALID_ARGUMENT "field: what", as MeshState's checks say it.
grpc::Status Invalid(const std::string& field, const std::string& what) {
  return ToGrpc(BadArg(field, what));
}

InterruptCheck ContextCheck(grpc::ServerContext* context) {
  return [context]() -> absl::Status {
    if (context->deadline() < std::chrono::system_clock::now()) {
      return absl::DeadlineExceededError("the deadline passed; nothing was changed");
    }
    if (context->IsCancelled()) return absl::CancelledError("the call was cancelled");
    return absl::OkStatus();
  };
}

const char* OperationName(const v1::RefineRequest& r) {
  switch (r.operation_case()) {
    case v1::RefineRequest::kRefinePoint: return "refine_point";
    case v1::RefineRequest::kRefineDiamond: return "refine_diamond";
    case v1::RefineRequest::kCoarsenDiamond: return "coarsen_diamond";
    case v1::RefineRequest::kRefineBox: return "refine_box";
    case v1::RefineRequest::kRefineToError: return "refine_to_error";
    case v1::RefineRequest::OPERATION_NOT_SET: break;
  }
  return "none";
}

}  // namespace

absl::StatusOr<std::unique_ptr<MeshServiceImpl>> MeshServiceImpl::Create(MeshStore* store,
                                                                         const Options& options) {
  std::unique_ptr<MeshServiceImpl> s(new MeshServiceImpl(store, options));
  // s is not shared yet: the lock costs nothing and lets the analysis check
  // the registry below.
  absl::MutexLock lock(&s->mu_);
  RangeIterator it(store->db(), store->meshes(), nullptr, "", std::string(1, '\x7f'));
  uint32_t max_id = 0;
  for (; it.Valid(); it.Next()) {
    auto slot = std::make_shared<MeshSlot>();
    const std::string name = it.key().ToString();
    slot->stored_error = DecodeMeshValue(
        name, std::string_view(it.value().data(), it.value().size()), &slot->id, &slot->stored);
    if (!slot->stored_error.ok()) {
      // Without a descriptor there is no id: the record stays, unusable.
      slot->id = 0;
      slot->stored.Clear();
      slot->stored.set_name(name);
    }
    max_id = std::max(max_id, slot->id);
    s->meshes_[name] = std::move(slot);
  }
  if (absl::Status st = it.status(); !st.ok()) return st;
  s->next_id_ = max_id + 1;
  return s;
}

size_t MeshServiceImpl::num_meshes() const {
  absl::MutexLock lock(&mu_);
  return meshes_.size();
}

absl::StatusOr<std::shared_ptr<MeshServiceImpl::MeshSlot>> MeshServiceImpl::FindSlot(
    const std::string& name) const {
  if (absl::Status st = ValidateMeshName(name); !st.ok()) return st;
  absl::MutexLock lock(&mu_);
  auto it = meshes_.find(name);
  if (it == meshes_.end()) return absl::NotFoundError(absl::StrCat("mesh '", name, "' not found"));
  return it->second;
}

std::shared_ptr<MeshState> MeshServiceImpl::Open(MeshSlot& slot) const {
  {
    absl::MutexLock lock(&slot.mu);
    if (slot.state) return slot.state;
  }
  absl::MutexLock opening(&slot.open_mu);
  {
    absl::MutexLock lock(&slot.mu);
    if (slot.state) return slot.state;  // another request opened it meanwhile
  }
  const std::string& name = slot.stored.name();
  const auto start = Clock::now();
  absl::Status error = slot.stored_error;
  if (error.ok()) {
    absl::StatusOr<std::unique_ptr<MeshState>> m =
        MeshState::Load(store_, slot.id, slot.stored, options_.limits);
    if (m.ok()) {
      std::shared_ptr<MeshState> state(std::move(*m));
      log_.Event("opened", absl::StrCat("mesh=", name, " version=", slot.stored.version(),
                                        " simplices=", state->ListEntry()->counts().simplices(),
                                        " ms=", MillisSince(start)));
      absl::MutexLock lock(&slot.mu);
      slot.state = state;
      return state;
    }
    error = m.status();
  }
  log_.Event("open_failed",
             absl::StrCat("mesh=", name, " message=\"", std::string(error.message()), "\""));
  std::shared_ptr<MeshState> broken =
      MeshState::Broken(store_, slot.id, slot.stored, error, options_.limits);
  absl::MutexLock lock(&slot.mu);
  slot.state = broken;
  return broken;
}

absl::StatusOr<std::shared_ptr<MeshState>> MeshServiceImpl::Find(const std::string& name) const {
  absl::StatusOr<std::shared_ptr<MeshSlot>> slot = FindSlot(name);
  if (!slot.ok()) return slot.status();
  std::shared_ptr<MeshState> state = Open(**slot);
  state->Touch(++ticks_);
  return state;
}

std::vector<std::shared_ptr<MeshState>> MeshServiceImpl::OpenMeshes() const {
  std::vector<std::shared_ptr<MeshSlot>> slots;
  {
    absl::MutexLock lock(&mu_);
    for (const auto& [name, slot] : meshes_) slots.push_back(slot);
  }
  std::vector<std::shared_ptr<MeshState>> open;
  for (const auto& slot : slots) {
    absl::MutexLock lock(&slot->mu);
    if (slot->state) open.push_back(slot->state);
  }
  return open;
}

size_t MeshServiceImpl::ResidentBytes() const {
  size_t total = 0;
  for (const auto& m : OpenMeshes()) total += m->ResidentBytes();
  return total;
}

void MeshServiceImpl::KeepWithinBudget() const {
  // glibc keeps freed memory in its arenas: give it back after a build
  // (UploadCubes) or an eviction.
  if (trim_.exchange(false)) malloc_trim(0);
  if (options_.cache_bytes == 0) return;
  absl::MutexLock budget(&budget_mu_);
  std::vector<std::pair<std::shared_ptr<MeshState>, size_t>> open;
  size_t total = 0;
  for (auto& m : OpenMeshes()) {
    const size_t bytes = m->ResidentBytes();
    total += bytes;
    if (bytes > 0) open.emplace_back(std::move(m), bytes);
  }
  if (total <= options_.cache_bytes || open.size() < 2) return;
  std::sort(open.begin(), open.end(), [](const auto& a, const auto& b) {
    return a.first->last_used() < b.first->last_used();
  });
  open.pop_back();  // the most recently used one stays
  size_t evicted = 0;
  for (const auto& [m, bytes] : open) {
    if (total <= options_.cache_bytes) break;
    if (!m->Evict()) continue;
    total -= bytes;
    ++evicted;
    log_.Event("evicted", absl::StrCat("mesh=", m->name(), " bytes=", bytes));
  }
  if (evicted > 0) malloc_trim(0);
}

template <typename Body, typename Fields>
grpc::Status MeshServiceImpl::Serve(const char* method, grpc::ServerContext* context, Body&& body,
                                    Fields&& fields) {
  const auto start = Clock::now();
  grpc::Status status = auth_.Check(*context);
  if (status.ok()) status = body();
  KeepWithinBudget();
  // After body: the fields may name what it read (a streamed mesh name).
  const LogFields f = fields();
  log_.Rpc(method, f.mesh, status, MillisSince(start), f.extra);
  return status;
}

grpc::Status MeshServiceImpl::CreateMesh(grpc::ServerContext* context,
                                         const v1::CreateMeshRequest* request, v1::Mesh* response) {
  return Serve("CreateMesh", context, [&]() -> grpc::Status {
    if (absl::Status st = MeshState::ValidateCreate(*request); !st.ok()) return ToGrpc(st);
    uint32_t id;
    {
      absl::MutexLock lock(&mu_);
      if (meshes_.contains(request->name()) || creating_.contains(request->name())) {
        return grpc::Status(grpc::StatusCode::ALREADY_EXISTS,
                            absl::StrCat("mesh '", request->name(), "' already exists"));
      }
      creating_.insert(request->name());
      id = next_id_++;
    }
    absl::StatusOr<std::unique_ptr<MeshState>> m =
        MeshState::Create(store_, id, *request, options_.limits);
    absl::MutexLock lock(&mu_);
    creating_.erase(request->name());
    if (!m.ok()) return ToGrpc(m.status());
    *response = *(*m)->ListEntry();
    (*m)->Touch(++ticks_);
    auto slot = std::make_shared<MeshSlot>();
    slot->id = id;
    slot->stored = *response;
    {
      absl::MutexLock slot_lock(&slot->mu);
      slot->state = std::shared_ptr<MeshState>(std::move(*m));
    }
    meshes_[request->name()] = std::move(slot);
    return grpc::Status::OK;
  }, [&] { return LogFields{request->name(), ""}; });
}

grpc::Status MeshServiceImpl::GetMesh(grpc::ServerContext* context, const v1::GetMeshRequest* request,
                                      v1::Mesh* response) {
  return Serve("GetMesh", context, [&]() -> grpc::Status {
    absl::StatusOr<std::shared_ptr<MeshSlot>> slot = FindSlot(request->name());
    if (!slot.ok()) return ToGrpc(slot.status());
    std::shared_ptr<MeshState> state;
    {
      absl::MutexLock lock(&(*slot)->mu);
      state = (*slot)->state;
      if (!state && (*slot)->stored_error.ok()) {
        *response = (*slot)->stored;  // not opened yet: as stored
        return grpc::Status::OK;
      }
    }
    if (!state) state = Open(**slot);
    absl::StatusOr<v1::Mesh> d = state->Descriptor();
    if (!d.ok()) return ToGrpc(d.status());
    *response = *std::move(d);
    return grpc::Status::OK;
  }, [&] { return LogFields{request->name(), ""}; });
}

grpc::Status MeshServiceImpl::ListMeshes(grpc::ServerContext* context, const v1::ListMeshesRequest*,
                                         v1::ListMeshesResponse* response) {
  return Serve("ListMeshes", context, [&]() -> grpc::Status {
    std::vector<std::shared_ptr<MeshSlot>> all;
    {
      absl::MutexLock lock(&mu_);
      for (const auto& [name, slot] : meshes_) all.push_back(slot);
    }
    for (const auto& slot : all) {
      std::shared_ptr<MeshState> state;
      {
        absl::MutexLock lock(&slot->mu);
        state = slot->state;
        if (!state) {
          *response->add_meshes() = slot->stored;  // not opened yet: as stored
          continue;
        }
      }
      if (std::optional<v1::Mesh> d = state->ListEntry()) *response->add_meshes() = *std::move(d);
    }
    return grpc::Status::OK;
  }, [&] { return LogFields{"", absl::StrCat("meshes=", response->meshes_size())}; });
}

grpc::Status MeshServiceImpl::DeleteMesh(grpc::ServerContext* context,
                                         const v1::DeleteMeshRequest* request,
                                         v1::DeleteMeshResponse*) {
  return Serve("DeleteMesh", context, [&]() -> grpc::Status {
    absl::StatusOr<std::shared_ptr<MeshState>> m = Find(request->name());
    if (!m.ok()) return ToGrpc(m.status());
    if (absl::Status st = (*m)->Delete(); !st.ok()) return ToGrpc(st);
    absl::MutexLock lock(&mu_);
    auto it = meshes_.find(request->name());
    if (it != meshes_.end()) {
      absl::MutexLock slot_lock(&it->second->mu);
      if (it->second->state == *m) meshes_.erase(it);
    }
    return grpc::Status::OK;
  }, [&] { return LogFields{request->name(), ""}; });
}

grpc::Status MeshServiceImpl::UploadCubes(grpc::ServerContext* context,
                                          grpc::ServerReader<v1::UploadCubesRequest>* reader,
                                          v1::UploadCubesResponse* response) {
  std::string name;
  uint64_t received = 0;
  return Serve("UploadCubes", context, [&]() -> grpc::Status {
    v1::UploadCubesRequest req;
    std::shared_ptr<MeshState> mesh;
    CubeMesh cubes;
    int d = 0, N = 0;
    size_t message = 0;
    const InterruptCheck interrupt = ContextCheck(context);
    while (reader->Read(&req)) {
      if (!mesh) {
        name = req.name();
        absl::StatusOr<std::shared_ptr<MeshState>> m = Find(name);
        if (!m.ok()) return ToGrpc(m.status());
        mesh = *m;
        if (mesh->kind() != v1::MESH_KIND_CUBES) {
          return grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                              absl::StrCat("mesh '", name, "' is not a CUBES mesh"));
        }
        d = mesh->dim();
        N = mesh->max_level();
        cubes.dim = d;
      } else if (!req.name().empty() && req.name() != name) {
        return Invalid("name", absl::StrCat("message ", message, " names '", req.name(),
                                    "', the first named '", name, "'"));
      }
      if (req.cubes_size() % (d + 1) != 0) {
        return Invalid("cubes", absl::StrCat("message ", message, " has ", req.cubes_size(),
                                    " values, not a multiple of d+1 = ", d + 1,
                                    " (a level, then d positions, per cube)"));
      }
      const size_t n = req.cubes_size() / (d + 1);
      // While receiving: the balanced mesh refines these cubes, and every
      // cube has at least d! simplices (Theorem 5.1).
      const uint64_t so_far = cubes.cubes.size() + n;
      if (absl::Status st = CheckCellLimit(
              absl::StrCat("the upload's ", so_far, " cubes so far (d! = ", Factorial(d),
                           " simplices or more each)"),
              {SaturatingMul(so_far, static_cast<uint64_t>(Factorial(d))), CountEstimate::kAtLeast},
              "simplices", options_.limits.max_cells);
          !st.ok()) {
        return ToGrpc(st);
      }
      for (size_t i = 0; i < n; ++i) {
        const uint32_t* v = req.cubes().data() + i * (d + 1);
        const size_t index = cubes.cubes.size();
        if (v[0] > static_cast<uint32_t>(N)) {
          return Invalid("cubes", absl::StrCat("cube ", index, " has level ", v[0],
                                      ", above the mesh's max_level ", N));
        }
        Cube c{static_cast<int>(v[0]), {}};
        for (int k = 0; k < d; ++k) {
          if (uint64_t{v[1 + k]} >= (uint64_t{1} << c.level)) {
            return Invalid("cubes", absl::StrCat("cube ", index, " of level ", c.level, " has position ",
                                        v[1 + k], " on axis ", k + 1, ", outside [0, 2^", c.level, ")"));
          }
          c.pos[k] = v[1 + k];
        }
        cubes.cubes.push_back(c);
      }
      received = cubes.cubes.size();
      ++message;
      if ((message & 63) == 0) {
        if (absl::Status st = interrupt(); !st.ok()) return ToGrpc(st);
      }
    }
    if (!mesh) return Invalid("name", "no message was received");
    if (absl::Status st = interrupt(); !st.ok()) return ToGrpc(st);
    absl::StatusOr<v1::Mesh> done = mesh->ReplaceCubes(cubes);
    trim_ = true;  // the build's gigabytes are free now
    if (!done.ok()) return ToGrpc(done.status());
    *response->mutable_mesh() = *std::move(done);
    response->set_cubes_received(received);
    return grpc::Status::OK;
  }, [&] { return LogFields{name, absl::StrCat("cubes=", received)}; });
}

grpc::Status MeshServiceImpl::UploadVolume(grpc::ServerContext* context,
                                           grpc::ServerReader<v1::UploadVolumeRequest>* reader,
                                           v1::UploadVolumeResponse* response) {
  std::string name;
  uint64_t received = 0;
  return Serve("UploadVolume", context, [&]() -> grpc::Status {
    v1::UploadVolumeRequest req;
    std::shared_ptr<MeshState> mesh;
    ScalarField volume;
    Padding padding = Padding::kClamp;
    int64_t expected = 0;
    size_t message = 0;
    const InterruptCheck interrupt = ContextCheck(context);
    while (reader->Read(&req)) {
      if (!mesh) {
        name = req.name();
        absl::StatusOr<std::shared_ptr<MeshState>> m = Find(name);
        if (!m.ok()) return ToGrpc(m.status());
        mesh = *m;
        const int d = mesh->dim();
        if (req.dims_size() != d) {
          return Invalid("dims", absl::StrCat("the first message must give ", d, " sides, not ",
                                      req.dims_size()));
        }
        std::array<int64_t, kMaxDim> size{1, 1, 1, 1, 1, 1};
        for (int k = 0; k < d; ++k) {
          if (req.dims(k) < 1 || req.dims(k) > kMaxVolumeSide) {
            return Invalid("dims", absl::StrCat("side ", k, " = ", req.dims(k), " is outside [1, ",
                                        kMaxVolumeSide, "]"));
          }
          size[k] = req.dims(k);
        }
        absl::StatusOr<ScalarField> f = MakeScalarField(d, size);
        if (!f.ok()) return Invalid("dims", std::string(f.status().message()));
        volume = *std::move(f);
        expected = volume.SampleCount();
        volume.values.clear();
        volume.values.reserve(expected);
        switch (req.padding()) {
          case v1::PADDING_UNSPECIFIED:
          case v1::PADDING_CLAMP: padding = Padding::kClamp; break;
          case v1::PADDING_ZERO: padding = Padding::kZero; break;
          case v1::PADDING_MIN: padding = Padding::kMin; break;
          default: return Invalid("padding", absl::StrCat("unknown value ", req.padding()));
        }
      } else {
        if (!req.name().empty() && req.name() != name) {
          return Invalid("name", absl::StrCat("message ", message, " names '", req.name(),
                                      "', the first named '", name, "'"));
        }
        if (req.dims_size() > 0) {
          bool same = req.dims_size() == volume.dim;
          for (int k = 0; same && k < volume.dim; ++k) same = req.dims(k) == volume.size[k];
          if (!same) return Invalid("dims", absl::StrCat("message ", message, " changes the sides"));
        }
      }
      const int64_t have = static_cast<int64_t>(volume.values.size());
      if (have + req.samples_size() > expected) {
        return Invalid("samples", absl::StrCat("more than the expected ", expected, " (",
                                    ShapeToString(volume), ")"));
      }
      for (int i = 0; i < req.samples_size(); ++i) {
        const float v = req.samples(i);
        if (!std::isfinite(v)) {
          return Invalid("samples", absl::StrCat("sample ", have + i, " is ", std::isnan(v) ? "NaN" : "infinite"));
        }
      }
      volume.values.insert(volume.values.end(), req.samples().begin(), req.samples().end());
      received = volume.values.size();
      ++message;
      if ((message & 63) == 0) {
        if (absl::Status st = interrupt(); !st.ok()) return ToGrpc(st);
      }
    }
    if (!mesh) return Invalid("name", "no message was received");
    if (static_cast<int64_t>(volume.values.size()) != expected) {
      return Invalid("samples", absl::StrCat("expected ", expected, " (", ShapeToString(volume),
                                  "), got ", volume.values.size()));
    }
    int level = 0;
    absl::StatusOr<ScalarField> grid = ToVertexGrid(volume, padding, &level);
    if (!grid.ok()) return Invalid("dims", std::string(grid.status().message()));
    if (level != mesh->max_level()) {
      return Invalid("dims", absl::StrCat("a ", ShapeToString(volume), " volume goes onto the vertex grid of level ", level,
          " (sides up to 2^", level, "+1), but the mesh's max_level is ", mesh->max_level(),
          ": its largest side must be in [2^", mesh->max_level() - 1, "+2, 2^", mesh->max_level(),
          "+1]"));
    }
    if (absl::Status st = interrupt(); !st.ok()) return ToGrpc(st);
    absl::StatusOr<v1::Mesh> done = mesh->SetField(*std::move(grid));
    if (!done.ok()) return ToGrpc(done.status());
    *response->mutable_mesh() = *std::move(done);
    response->set_samples_received(received);
    return grpc::Status::OK;
  }, [&] { return LogFields{name, absl::StrCat("samples=", received)}; });
}

grpc::Status MeshServiceImpl::Refine(
    grpc::ServerContext* context,
    grpc::ServerReaderWriter<v1::RefineResponse, v1::RefineRequest>* stream) {
  uint64_t requests = 0, failed = 0;
  std::string last_name;
  bool served = false;  // the token was good: the line gets the counts
  return Serve("Refine", context, [&]() -> grpc::Status {
    served = true;
    // Tells clients that an answer may take several messages (proto).
    context->AddInitialMetadata("diamesh-refine-answers", "chunked");
    const InterruptCheck interrupt = ContextCheck(context);
    v1::RefineRequest req;
    while (stream->Read(&req)) {
      const auto start = Clock::now();
      ++requests;
      std::shared_ptr<MeshState> mesh;  // found: a failure reports its version
      const absl::StatusOr<AnswerOptions> options =
          ParseAnswerOptions(req, options_.limits.max_message_bytes);
      const absl::StatusOr<RefineAnswer> answer = [&]() -> absl::StatusOr<RefineAnswer> {
        absl::StatusOr<std::shared_ptr<MeshState>> m = Find(req.name());
        if (!m.ok()) return m.status();
        mesh = *m;
        if (!options.ok()) return options.status();
        return mesh->Refine(req, interrupt);
      }();
      KeepWithinBudget();
      last_name = req.name();
      const absl::Status st = answer.status();
      bool written = true;
      uint64_t version = 0;
      if (st.ok()) {
        version = answer->version;
        written = WriteRefineAnswer(*answer, *options, req.request_id(),
                                    [&](const v1::RefineResponse& r) { return stream->Write(r); });
      } else {
        // The call itself is over: its code ends the stream (the client
        // could race an OK stream status past its own deadline), and the
        // failed request changed nothing.
        if (absl::Status over = interrupt(); !over.ok()) {
          ++failed;
          return ToGrpc(over);
        }
        ++failed;
        v1::RefineResponse resp;
        resp.set_request_id(req.request_id());
        resp.set_last(true);
        resp.mutable_status()->set_code(static_cast<int>(st.code()));
        resp.mutable_status()->set_message(std::string(st.message()));
        if (mesh) {
          if (absl::StatusOr<v1::Mesh> d = mesh->Descriptor(); d.ok()) {
            resp.set_version(d->version());
            *resp.mutable_counts() = d->counts();
          }
        }
        version = resp.version();
        written = stream->Write(resp);
      }
      const double ms = MillisSince(start);
      log_.Rpc("Refine.request", req.name(), ToGrpc(st), ms,
               absl::StrCat("request_id=", req.request_id(), " op=", OperationName(req),
                            " version=", version,
                            " removed=", st.ok() ? answer->removed_simplices() : 0,
                            " added=", st.ok() ? answer->added_simplices() : 0));
      if (!written) break;
    }
    if (context->IsCancelled()) return grpc::Status(grpc::StatusCode::CANCELLED, "the stream was cancelled");
    return grpc::Status::OK;
  }, [&] {
    return served ? LogFields{last_name, absl::StrCat("requests=", requests, " failed=", failed)}
                  : LogFields{"", ""};
  });
}

grpc::Status MeshServiceImpl::Extract(grpc::ServerContext* context, const v1::ExtractRequest* request,
                                      grpc::ServerWriter<v1::ExtractResponse>* writer) {
  uint64_t total = 0;
  uint64_t version = 0;
  return Serve("Extract", context, [&]() -> grpc::Status {
    absl::StatusOr<std::shared_ptr<MeshState>> m = Find(request->name());
    if (!m.ok()) return ToGrpc(m.status());
    const MeshState& mesh = **m;
    const int d = mesh.dim();
    const int grid = mesh.grid();
    absl::StatusOr<ExtractPlan> plan = ParseExtractRequest(*request, d, grid);
    if (!plan.ok()) return ToGrpc(plan.status());
    const bool from_explicit = plan->from_explicit, as_diamonds = plan->as_diamonds;
    const VertexForm form = plan->form;
    const std::optional<GridBox>& box = plan->box;
    const bool lod = plan->lod_error > 0;
    if (lod && mesh.kind() != v1::MESH_KIND_DIAMONDS) {
      return Invalid("lod_error", "a level of detail applies to DIAMONDS meshes only");
    }
    if (from_explicit && !mesh.stores_explicit()) {
      return grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                          absl::StrCat("mesh '", mesh.name(), "' has no explicit store (storage ",
                                       v1::StorageForm_Name(v1::STORAGE_FORM_DIAMOND), ")"));
    }
    if (!from_explicit && !mesh.stores_diamonds()) {
      return grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                          absl::StrCat("mesh '", mesh.name(),
                                       "' stores explicit simplices only; use source EXPLICIT"));
    }
    absl::StatusOr<MeshState::View> view = mesh.Read(request->version());
    if (!view.ok()) return ToGrpc(view.status());
    version = view->version;
    if (lod && !view->field) {
      return grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                          absl::StrCat("mesh '", mesh.name(), "' has no field samples; lod_error needs them"));
    }
    const bool values = request->with_values() && view->field;
    // Bound a message's size: coords are varints of at most 5 bytes, packed
    // vertices 8 bytes.
    const size_t per_vertex = form == VertexForm::kPacked ? 8 : d * 5;
    const size_t per_simplex = (d + 1) * per_vertex + (values ? (d + 1) * 4 : 0) + 1;
    const size_t room = options_.limits.max_message_bytes > 4096 ? options_.limits.max_message_bytes - 4096 : 1;
    size_t chunk = request->chunk_simplices() == 0 ? 65536 : request->chunk_simplices();
    chunk = std::max<size_t>(1, std::min(chunk, room / per_simplex));
    std::optional<FieldSampler> sampler;
    if (values) sampler.emplace(view->field.get(), mesh.max_level(), grid);
    v1::ExtractResponse resp;
    resp.set_version(version);
    grpc::WriteOptions wo;
    std::unique_ptr<ExtractSink> sink;
    if (as_diamonds) {
      // As many simplices per message as the other encodings: small
      // messages (some 30 KB) let the client expand one while the next is
      // read.
      const size_t records_chunk = request->chunk_simplices() == 0 ? 65536 : request->chunk_simplices();
      sink = std::make_unique<DiamondChunker>(d, grid, records_chunk, room,
                                              [&](v1::DiamondRecordBlock& b) {
                                                resp.mutable_diamonds()->Swap(&b);
                                                const bool ok = writer->Write(resp, wo);
                                                resp.mutable_diamonds()->Swap(&b);
                                                return ok;
                                              });
    } else {
      sink = std::make_unique<SimplexChunker>(d, grid, chunk, sampler ? &*sampler : nullptr, form,
                                              [&](v1::Simplices& s) {
                                                resp.mutable_simplices()->Swap(&s);
                                                const bool ok = writer->Write(resp, wo);
                                                resp.mutable_simplices()->Swap(&s);
                                                return ok;
                                              });
    }
    const InterruptCheck interrupt = ContextCheck(context);
    absl::Status st;
    if (lod) {
      st = ExtractLevelOfDetail(*store_, view->snapshot.get(), mesh.id(), d, grid, *view->field,
                                request->lod_error(), box, interrupt, *sink);
    } else if (from_explicit) {
      st = ExtractFromExplicit(*store_, view->snapshot.get(), mesh.id(), d, grid, box, interrupt, *sink);
    } else {
      st = ExtractFromRecords(*store_, view->snapshot.get(), mesh.id(), d, grid, box, interrupt, *sink);
    }
    total = sink->total();
    if (!st.ok()) return ToGrpc(st);
    if (total == 0) {
      if (as_diamonds) {
        resp.mutable_diamonds()->set_dim(d);
        resp.mutable_diamonds()->set_grid(grid);
      } else {
        resp.mutable_simplices()->set_dim(d);
        resp.mutable_simplices()->set_grid(grid);
      }
      if (!writer->Write(resp)) return grpc::Status(grpc::StatusCode::CANCELLED, "the client went away");
    }
    return grpc::Status::OK;
  }, [&] {
    return LogFields{request->name(),
                     absl::StrCat("version=", version, " simplices=", total, " source=",
                                  request->source() == v1::EXTRACT_SOURCE_EXPLICIT ? "explicit" : "diamond")};
  });
}

grpc::Status MeshServiceImpl::Stats(grpc::ServerContext* context, const v1::StatsRequest* request,
                                    v1::StatsResponse* response) {
  return Serve("Stats", context, [&]() -> grpc::Status {
    absl::StatusOr<std::shared_ptr<MeshState>> m = Find(request->name());
    if (!m.ok()) return ToGrpc(m.status());
    const MeshState& mesh = **m;
    if (request->compact()) {
      if (absl::Status st = store_->CompactMesh(mesh.id()); !st.ok()) return ToGrpc(st);
    }
    absl::StatusOr<v1::Mesh> desc = mesh.Descriptor();
    if (!desc.ok()) return ToGrpc(desc.status());
    const uint64_t simplices = desc->counts().simplices();
    auto add = [&](v1::StorageForm form,
                   std::initializer_list<rocksdb::ColumnFamilyHandle*> cfs) -> absl::Status {
      v1::StorageBytes* b = response->add_storage();
      b->set_form(form);
      for (auto* cf : cfs) {
        absl::StatusOr<MeshStore::RangeBytes> r = store_->Bytes(cf, mesh.id());
        if (!r.ok()) return r.status();
        b->set_sst_bytes(b->sst_bytes() + r->sst);
        b->set_memtable_bytes(b->memtable_bytes() + r->memtable);
        b->set_total_bytes(b->total_bytes() + r->total);
      }
      b->set_bytes_per_simplex(simplices ? static_cast<double>(b->total_bytes()) / simplices : 0.0);
      return absl::OkStatus();
    };
    if (mesh.stores_diamonds()) {
      absl::Status st = mesh.kind() == v1::MESH_KIND_CUBES
                            ? add(v1::STORAGE_FORM_DIAMOND, {store_->diamonds(), store_->cubes()})
                            : add(v1::STORAGE_FORM_DIAMOND, {store_->diamonds()});
      if (!st.ok()) return ToGrpc(st);
    }
    if (mesh.stores_explicit()) {
      if (absl::Status st = add(v1::STORAGE_FORM_EXPLICIT, {store_->simplices()}); !st.ok()) {
        return ToGrpc(st);
      }
    }
    *response->mutable_mesh() = *std::move(desc);
    return grpc::Status::OK;
  }, [&] { return LogFields{request->name(), ""}; });
}

}  // namespace diamesh::server
