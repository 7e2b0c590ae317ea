// diameshd's gRPC handlers through a real server on a loopback port (in
// this process) and the generated client stub: auth, every RPC with good
// and bad input, the Refine stream going on after a failed request,
// deadlines, Extract chunks.
#include "server/mesh_service.h"

#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <random>
#include <set>

#include "client/mesh_client.h"
#include "client/record_block.h"
#include "core/encoding/diamond_encoding.h"
#include "core/validate/validate.h"
#include "google/protobuf/descriptor.pb.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "grpc/reflection/v1/reflection.grpc.pb.h"
#include "server/reflection_v1.h"

namespace diamesh::server {
namespace {

namespace v1 = diamesh::v1;

class ServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (std::filesystem::temp_directory_path() / "diamesh_svc_XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
    Start();
  }
  void TearDown() override {
    Stop();
    std::filesystem::remove_all(dir_);
  }
  void Start(uint64_t max_cells = 2'000'000, size_t max_message_bytes = size_t{64} << 20,
             size_t cache_bytes = 0) {
    store_ = *MeshStore::Open(dir_);
    MeshServiceImpl::Options opt;
    opt.auth_token = "s3cret";
    opt.limits.max_cells = max_cells;
    opt.limits.max_message_bytes = max_message_bytes;
    opt.limits.sync = false;
    opt.log = false;
    opt.cache_bytes = cache_bytes;
    service_ = *MeshServiceImpl::Create(store_.get(), opt);
    grpc::EnableDefaultHealthCheckService(true);
    grpc::ServerBuilder b;
    int port = 0;
    b.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    b.RegisterService(service_.get());
    b.SetOption(ReflectionV1Option());
    server_ = b.BuildAndStart();
    ASSERT_NE(port, 0);
    port_ = port;
    channel_ = grpc::CreateChannel(absl::StrCat("127.0.0.1:", port), grpc::InsecureChannelCredentials());
    stub_ = v1::MeshService::NewStub(channel_);
  }
  void Stop() {
    server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(1));
    server_.reset();
    service_.reset();
    ASSERT_TRUE(store_->Close().ok());
    store_.reset();
  }
  std::unique_ptr<grpc::ClientContext> Ctx(bool token = true) {
    auto ctx = std::make_unique<grpc::ClientContext>();
    if (token) ctx->AddMetadata("authorization", "Bearer s3cret");
    return ctx;
  }
  grpc::Status Create(const std::string& name, int d, int N, v1::MeshKind kind,
                      v1::StorageForm storage = v1::STORAGE_FORM_BOTH, const std::string& field = "",
                      v1::Mesh* out = nullptr) {
    const v1::CreateMeshRequest r = client::CreateMeshRequestOf(name, d, N, kind, storage, field);
    v1::Mesh m;
    auto ctx = Ctx();
    grpc::Status st = stub_->CreateMesh(ctx.get(), r, &m);
    if (out) *out = m;
    return st;
  }
  std::vector<v1::ExtractResponse> Extract(const v1::ExtractRequest& r, grpc::Status* st) {
    auto ctx = Ctx();
    auto reader = stub_->Extract(ctx.get(), r);
    std::vector<v1::ExtractResponse> out;
    v1::ExtractResponse resp;
    while (reader->Read(&resp)) out.push_back(resp);
    *st = reader->Finish();
    return out;
  }

  grpc::Status Delete(const std::string& name) {
    v1::DeleteMeshRequest r;
    r.set_name(name);
    v1::DeleteMeshResponse resp;
    auto ctx = Ctx();
    return stub_->DeleteMesh(ctx.get(), r, &resp);
  }
  // Sends the requests on one Refine stream; the responses in order.
  std::vector<v1::RefineResponse> RefineAll(const std::vector<v1::RefineRequest>& reqs) {
    auto ctx = Ctx();
    auto stream = stub_->Refine(ctx.get());
    for (const auto& r : reqs) stream->Write(r);
    stream->WritesDone();
    // One response per request: an answer's messages merged until `last`.
    std::vector<v1::RefineResponse> out;
    v1::RefineResponse resp;
    bool open = false;
    while (stream->Read(&resp)) {
      if (open) {
        out.back().MergeFrom(resp);
      } else {
        out.push_back(resp);
      }
      open = !resp.last();
    }
    EXPECT_FALSE(open) << "an answer without its last message";
    EXPECT_TRUE(stream->Finish().ok());
    return out;
  }
  grpc::Status UploadVolume(const std::string& name, const std::vector<int64_t>& dims,
                            const std::vector<float>& samples, v1::UploadVolumeResponse* vr) {
    auto ctx = Ctx();
    auto w = stub_->UploadVolume(ctx.get(), vr);
    v1::UploadVolumeRequest r;
    r.set_name(name);
    for (int64_t x : dims) r.add_dims(x);
    for (float v : samples) r.add_samples(v);
    w->Write(r);
    w->WritesDone();
    return w->Finish();
  }
  // The whole extraction as one indexed mesh (packed vertices), or the
  // status it failed with.
  SimplexMesh ExtractMesh(const std::string& name, int d, int grid, grpc::Status* st) {
    v1::ExtractRequest er;
    er.set_name(name);
    er.set_vertex_encoding(v1::VERTEX_ENCODING_PACKED);
    std::vector<uint64_t> packed;
    for (const auto& m : Extract(er, st)) {
      packed.insert(packed.end(), m.simplices().packed_vertices().begin(),
                    m.simplices().packed_vertices().end());
    }
    return IndexExpanded(d, grid, packed);
  }

  std::string dir_;
  int port_ = 0;
  std::unique_ptr<MeshStore> store_;
  std::unique_ptr<MeshServiceImpl> service_;
  std::unique_ptr<grpc::Server> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::MeshService::Stub> stub_;
};

TEST_F(ServiceTest, TokenIsRequiredButHealthIsOpen) {
  v1::ListMeshesResponse list;
  auto no = Ctx(false);
  EXPECT_EQ(stub_->ListMeshes(no.get(), {}, &list).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  auto wrong = std::make_unique<grpc::ClientContext>();
  wrong->AddMetadata("authorization", "Bearer nope");
  EXPECT_EQ(stub_->ListMeshes(wrong.get(), {}, &list).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  auto yes = Ctx();
  EXPECT_TRUE(stub_->ListMeshes(yes.get(), {}, &list).ok());
  auto health = grpc::health::v1::Health::NewStub(channel_);
  grpc::ClientContext hctx;
  grpc::health::v1::HealthCheckRequest hreq;
  grpc::health::v1::HealthCheckResponse hresp;
  EXPECT_TRUE(health->Check(&hctx, hreq, &hresp).ok());
  EXPECT_EQ(hresp.status(), grpc::health::v1::HealthCheckResponse::SERVING);
}

TEST_F(ServiceTest, ManagementCalls) {
  v1::Mesh m;
  ASSERT_TRUE(Create("a", 3, 4, v1::MESH_KIND_CUBES, v1::STORAGE_FORM_UNSPECIFIED, "", &m).ok());
  EXPECT_EQ(m.version(), 1u);
  EXPECT_EQ(m.grid(), 5);
  EXPECT_EQ(m.storage(), v1::STORAGE_FORM_DIAMOND);
  EXPECT_EQ(m.counts().simplices(), 6u);
  EXPECT_EQ(m.counts().vertices(), 8u);
  EXPECT_EQ(Create("a", 3, 4, v1::MESH_KIND_CUBES).error_code(), grpc::StatusCode::ALREADY_EXISTS);
  EXPECT_EQ(Create("b", 9, 4, v1::MESH_KIND_CUBES).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(Create("b", 3, 4, v1::MESH_KIND_DIAMONDS, v1::STORAGE_FORM_BOTH, "nope").error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  ASSERT_TRUE(Create("b", 2, 5, v1::MESH_KIND_DIAMONDS, v1::STORAGE_FORM_BOTH, "sphere", &m).ok());
  EXPECT_TRUE(m.has_field_samples());
  v1::GetMeshRequest g;
  g.set_name("b");
  auto c1 = Ctx();
  ASSERT_TRUE(stub_->GetMesh(c1.get(), g, &m).ok());
  EXPECT_EQ(m.kind(), v1::MESH_KIND_DIAMONDS);
  g.set_name("zz");
  auto c2 = Ctx();
  EXPECT_EQ(stub_->GetMesh(c2.get(), g, &m).error_code(), grpc::StatusCode::NOT_FOUND);
  v1::ListMeshesResponse list;
  auto c3 = Ctx();
  ASSERT_TRUE(stub_->ListMeshes(c3.get(), {}, &list).ok());
  ASSERT_EQ(list.meshes_size(), 2);
  EXPECT_EQ(list.meshes(0).name(), "a");
  v1::DeleteMeshRequest del;
  del.set_name("a");
  v1::DeleteMeshResponse dresp;
  auto c4 = Ctx();
  ASSERT_TRUE(stub_->DeleteMesh(c4.get(), del, &dresp).ok());
  auto c5 = Ctx();
  EXPECT_EQ(stub_->DeleteMesh(c5.get(), del, &dresp).error_code(), grpc::StatusCode::NOT_FOUND);
  // Stats: both forms, with bytes.
  v1::StatsRequest sreq;
  sreq.set_name("b");
  v1::StatsResponse stats;
  auto c6 = Ctx();
  ASSERT_TRUE(stub_->Stats(c6.get(), sreq, &stats).ok());
  ASSERT_EQ(stats.storage_size(), 2);
  EXPECT_EQ(stats.storage(0).form(), v1::STORAGE_FORM_DIAMOND);
  EXPECT_EQ(stats.storage(1).form(), v1::STORAGE_FORM_EXPLICIT);
  EXPECT_GT(stats.storage(1).total_bytes(), 0u);
  // After a restart, the same meshes.
  Stop();
  Start();
  auto c7 = Ctx();
  ASSERT_TRUE(stub_->ListMeshes(c7.get(), {}, &list).ok());
  ASSERT_EQ(list.meshes_size(), 1);
  EXPECT_EQ(list.meshes(0).name(), "b");
  EXPECT_TRUE(Create("a", 3, 4, v1::MESH_KIND_CUBES).ok());
}

TEST_F(ServiceTest, UploadCubesAndVolume) {
  ASSERT_TRUE(Create("c", 2, 4, v1::MESH_KIND_CUBES).ok());
  auto upload = [&](const std::vector<std::vector<uint32_t>>& messages, v1::UploadCubesResponse* resp) {
    auto ctx = Ctx();
    auto w = stub_->UploadCubes(ctx.get(), resp);
    bool first = true;
    for (const auto& values : messages) {
      v1::UploadCubesRequest r;
      if (first) r.set_name("c");
      first = false;
      for (uint32_t v : values) r.add_cubes(v);
      if (!w->Write(r)) break;
    }
    w->WritesDone();
    return w->Finish();
  };
  v1::UploadCubesResponse resp;
  // Four level-1 cubes in two messages.
  ASSERT_TRUE(upload({{1, 0, 0, 1, 1, 0}, {1, 0, 1, 1, 1, 1}}, &resp).ok());
  EXPECT_EQ(resp.cubes_received(), 4u);
  EXPECT_EQ(resp.mesh().version(), 2u);
  EXPECT_EQ(resp.mesh().counts().cubes(), 4u);
  EXPECT_EQ(resp.mesh().counts().simplices(), 8u);
  EXPECT_EQ(upload({{1, 0, 0, 1}}, &resp).error_code(), grpc::StatusCode::INVALID_ARGUMENT);  // not 3k
  EXPECT_EQ(upload({{1, 0, 0, 1, 1, 0, 1, 0, 1}}, &resp).error_code(), grpc::StatusCode::INVALID_ARGUMENT);  // gap
  EXPECT_EQ(upload({{1, 0, 0, 1, 1, 0, 1, 0, 1, 1, 1, 1, 0, 0, 0}}, &resp).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);  // overlap
  EXPECT_EQ(upload({{1, 2, 0}}, &resp).error_code(), grpc::StatusCode::INVALID_ARGUMENT);  // position
  EXPECT_EQ(upload({{9, 0, 0}}, &resp).error_code(), grpc::StatusCode::INVALID_ARGUMENT);  // level
  v1::GetMeshRequest g;
  g.set_name("c");
  v1::Mesh m;
  auto c1 = Ctx();
  ASSERT_TRUE(stub_->GetMesh(c1.get(), g, &m).ok());
  EXPECT_EQ(m.version(), 2u);

  auto volume = [&](const std::vector<int64_t>& dims, const std::vector<float>& samples,
                    v1::UploadVolumeResponse* vr) {
    auto ctx = Ctx();
    auto w = stub_->UploadVolume(ctx.get(), vr);
    v1::UploadVolumeRequest r;
    r.set_name("c");
    for (int64_t x : dims) r.add_dims(x);
    for (size_t i = 0; i < samples.size() / 2; ++i) r.add_samples(samples[i]);
    w->Write(r);
    v1::UploadVolumeRequest r2;
    for (size_t i = samples.size() / 2; i < samples.size(); ++i) r2.add_samples(samples[i]);
    w->Write(r2);
    w->WritesDone();
    return w->Finish();
  };
  std::vector<float> s(17 * 17);
  for (size_t i = 0; i < s.size(); ++i) s[i] = static_cast<float>(i % 17);
  v1::UploadVolumeResponse vr;
  EXPECT_EQ(volume({17, 17}, std::vector<float>(s.begin(), s.end() - 1), &vr).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  std::vector<float> nan = s;
  nan[5] = std::nanf("");
  EXPECT_EQ(volume({17, 17}, nan, &vr).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(volume({5, 5}, std::vector<float>(25, 1.0f), &vr).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  ASSERT_TRUE(volume({17, 17}, s, &vr).ok());
  EXPECT_EQ(vr.samples_received(), s.size());
  EXPECT_TRUE(vr.mesh().has_field_samples());
  // Values come with the extraction: x varies fastest, value = x on grid N.
  v1::ExtractRequest er;
  er.set_name("c");
  er.set_with_values(true);
  grpc::Status st;
  const auto msgs = Extract(er, &st);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_EQ(msgs.size(), 1u);
  const v1::Simplices& x = msgs[0].simplices();
  ASSERT_EQ(x.values_size() * 2, x.coords_size());
  for (int v = 0; v < x.values_size(); ++v) EXPECT_FLOAT_EQ(x.values(v), x.coords(2 * v) / 2.0f);
}

TEST_F(ServiceTest, RefineStreamGoesOnAfterAFailure) {
  ASSERT_TRUE(Create("r", 3, 5, v1::MESH_KIND_DIAMONDS).ok());
  auto ctx = Ctx();
  auto stream = stub_->Refine(ctx.get());
  std::vector<v1::RefineRequest> reqs(4);
  for (auto& r : reqs) r.set_name("r");
  reqs[0].set_request_id(10);
  for (double v : {0.2, 0.3, 0.4}) reqs[0].mutable_refine_point()->add_point(v);
  reqs[0].mutable_refine_point()->set_level(2);
  reqs[1].set_request_id(11);  // no operation
  reqs[2].set_request_id(12);
  for (double v : {0.2, 0.3}) reqs[2].mutable_refine_point()->add_point(v);  // wrong dimension
  reqs[3].set_request_id(13);
  for (uint32_t c : {16u, 16u, 16u}) reqs[3].mutable_refine_diamond()->add_centre(c);  // the root
  for (const auto& r : reqs) ASSERT_TRUE(stream->Write(r));
  v1::RefineRequest missing;
  missing.set_name("nothere");
  missing.set_request_id(14);
  missing.mutable_refine_diamond()->add_centre(1);
  ASSERT_TRUE(stream->Write(missing));
  stream->WritesDone();
  std::vector<v1::RefineResponse> out;
  v1::RefineResponse resp;
  while (stream->Read(&resp)) out.push_back(resp);
  ASSERT_TRUE(stream->Finish().ok());
  ASSERT_EQ(out.size(), 5u);
  for (size_t i = 0; i < out.size(); ++i) EXPECT_EQ(out[i].request_id(), 10 + i);
  EXPECT_EQ(out[0].status().code(), 0);
  EXPECT_EQ(out[0].version(), 2u);
  EXPECT_GT(out[0].added().coords_size(), 0);
  EXPECT_EQ(out[0].removed().coords_size() % 12, 0);
  EXPECT_EQ(out[1].status().code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(out[1].version(), 2u);
  EXPECT_EQ(out[2].status().code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(out[2].status().message().find("refine_point.point"), std::string::npos);
  EXPECT_EQ(out[3].status().code(), 0);  // refined already: nothing to do
  EXPECT_EQ(out[3].version(), 2u);
  EXPECT_EQ(out[4].status().code(), grpc::StatusCode::NOT_FOUND);

  // Extract: diamond and explicit agree, chunks have the asked size.
  v1::ExtractRequest er;
  er.set_name("r");
  er.set_chunk_simplices(7);
  grpc::Status st;
  const auto a = Extract(er, &st);
  ASSERT_TRUE(st.ok());
  er.set_source(v1::EXTRACT_SOURCE_EXPLICIT);
  const auto b = Extract(er, &st);
  ASSERT_TRUE(st.ok());
  ASSERT_EQ(a.size(), b.size());
  uint64_t total = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].version(), 2u);
    if (i + 1 < a.size()) {
      EXPECT_EQ(a[i].simplices().coords_size(), 7 * 12);
    }
    total += a[i].simplices().coords_size() / 12;
  }
  EXPECT_EQ(total, out[0].counts().simplices());
  er.set_version(1);
  er.set_source(v1::EXTRACT_SOURCE_DIAMOND);
  const auto old = Extract(er, &st);
  ASSERT_TRUE(st.ok());
  ASSERT_EQ(old.size(), 1u);
  EXPECT_EQ(old[0].simplices().coords_size(), 6 * 12);  // the root diamond
  er.set_version(99);
  Extract(er, &st);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::OUT_OF_RANGE);
  er.set_version(0);
  er.set_lod_error(0.5);
  Extract(er, &st);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::FAILED_PRECONDITION);  // no field
  er.set_lod_error(0);
  er.mutable_box()->add_lo(0);
  Extract(er, &st);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
}

TEST_F(ServiceTest, DeadlinesAreHonoured) {
  ASSERT_TRUE(Create("big", 3, 7, v1::MESH_KIND_CUBES, v1::STORAGE_FORM_DIAMOND).ok());
  auto ctx = Ctx();
  ctx->set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(300));
  auto stream = stub_->Refine(ctx.get());
  v1::RefineRequest r;
  r.set_name("big");
  for (double v : {0.0, 0.0, 0.0}) r.mutable_refine_box()->mutable_box()->add_lo(v);
  for (double v : {1.0, 1.0, 1.0}) r.mutable_refine_box()->mutable_box()->add_hi(v);
  r.mutable_refine_box()->set_level(6);  // 262144 cubes: far more than 300 ms
  stream->Write(r);
  stream->WritesDone();
  v1::RefineResponse resp;
  while (stream->Read(&resp)) {
  }
  EXPECT_EQ(stream->Finish().error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  // The mesh is unchanged (give the handler time to notice and revert).
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  v1::GetMeshRequest g;
  g.set_name("big");
  v1::Mesh m;
  auto c1 = Ctx();
  ASSERT_TRUE(stub_->GetMesh(c1.get(), g, &m).ok());
  EXPECT_EQ(m.version(), 1u);
  EXPECT_EQ(m.counts().cubes(), 1u);
}

TEST_F(ServiceTest, ResourceLimits) {
  Stop();
  Start(/*max_cells=*/500);
  ASSERT_TRUE(Create("s", 3, 5, v1::MESH_KIND_DIAMONDS).ok());
  auto ctx = Ctx();
  auto stream = stub_->Refine(ctx.get());
  v1::RefineRequest r;
  r.set_name("s");
  for (double v : {0.0, 0.0, 0.0}) r.mutable_refine_box()->mutable_box()->add_lo(v);
  for (double v : {1.0, 1.0, 1.0}) r.mutable_refine_box()->mutable_box()->add_hi(v);
  r.mutable_refine_box()->set_level(4);
  stream->Write(r);
  stream->WritesDone();
  v1::RefineResponse resp;
  ASSERT_TRUE(stream->Read(&resp));
  EXPECT_EQ(resp.status().code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(resp.version(), 1u);
  EXPECT_EQ(resp.counts().simplices(), 6u);
  EXPECT_TRUE(stream->Finish().ok());
}

// A change whose simplices do not fit one message is refused, changing
// nothing; asked with counts_only, the same change commits and its answer
// has the version and counts and no simplices.
// One request's answer, read with the generated stub alone: every message
// until the one marked last, then the end of the stream.
std::vector<v1::RefineResponse> ReadAnswer(v1::MeshService::Stub& stub,
                                           std::unique_ptr<grpc::ClientContext> ctx,
                                           const v1::RefineRequest& req) {
  auto stream = stub.Refine(ctx.get());
  EXPECT_TRUE(stream->Write(req));
  EXPECT_TRUE(stream->WritesDone());
  std::vector<v1::RefineResponse> out;
  v1::RefineResponse resp;
  while (stream->Read(&resp)) {
    EXPECT_TRUE(out.empty() || !out.back().last()) << "a message after the last";
    out.push_back(resp);
  }
  EXPECT_TRUE(stream->Finish().ok());
  EXPECT_FALSE(out.empty());
  if (!out.empty()) {
    EXPECT_TRUE(out.back().last());
  }
  return out;
}

// The removed (or added) simplices of an answer's messages as packed
// points, in order: coords, or records expanded by core's decoder.
std::vector<uint64_t> PartsOf(const std::vector<v1::RefineResponse>& answer, bool removed) {
  std::vector<uint64_t> pts;
  for (const v1::RefineResponse& m : answer) {
    const v1::Simplices& s = removed ? m.removed() : m.added();
    const int d = s.dim();
    for (int i = 0; d > 0 && i + d <= s.coords_size(); i += d) {
      Point p{};
      for (int k = 0; k < d; ++k) p[k] = s.coords(i + k);
      pts.push_back(PackPoint(d, p));
    }
    const v1::DiamondRecordBlock& b = removed ? m.removed_diamonds() : m.added_diamonds();
    if (b.count() == 0) continue;
    DiamondRecords records;
    EXPECT_TRUE(client::DecodeRecordBlock(b, &records).ok());
    std::vector<uint64_t> buf;
    EXPECT_TRUE(client::ExpandRecords(records, buf, [&](const uint64_t* x, size_t n) {
                  pts.insert(pts.end(), x, x + n * (records.dim + 1));
                  return absl::OkStatus();
                }).ok());
  }
  return pts;
}

// A change bigger than one message: its answer comes in messages none
// over the asked size (or the server's limit), the first with the version
// and counts, the last marked; as simplices and as diamond records alike,
// the records expanding to the same simplices in the same order.
TEST_F(ServiceTest, BigAnswersComeInMessagesUnderTheLimit) {
  Stop();
  Start(/*max_cells=*/2'000'000, /*max_message_bytes=*/64 << 10);
  auto box_request = [](const std::string& name) {
    v1::RefineRequest r;
    r.set_name(name);
    for (double v : {0.0, 0.0, 0.0}) r.mutable_refine_box()->mutable_box()->add_lo(v);
    for (double v : {1.0, 1.0, 1.0}) r.mutable_refine_box()->mutable_box()->add_hi(v);
    r.mutable_refine_box()->set_level(4);
    return r;
  };
  struct Case {
    std::string name;
    v1::DeltaEncoding encoding;
    uint32_t max_bytes;  // asked; 0: the default, lowered to the server's 64 KiB
  };
  std::vector<std::vector<uint64_t>> removed, added;
  std::vector<size_t> wire;  // the answer's bytes
  for (const Case& c : {Case{"a", v1::DELTA_ENCODING_SIMPLICES, 0},
                        Case{"b", v1::DELTA_ENCODING_SIMPLICES, 4096},
                        Case{"c", v1::DELTA_ENCODING_DIAMONDS, 4096},
                        Case{"d", v1::DELTA_ENCODING_DIAMONDS, 0}}) {
    SCOPED_TRACE(c.name);
    ASSERT_TRUE(Create(c.name, 3, 5, v1::MESH_KIND_DIAMONDS).ok());
    v1::RefineRequest r = box_request(c.name);
    r.set_request_id(7);
    r.set_delta_encoding(c.encoding);
    r.set_max_response_bytes(c.max_bytes);
    const std::vector<v1::RefineResponse> answer = ReadAnswer(*stub_, Ctx(), r);
    size_t bytes = 0;
    for (const v1::RefineResponse& m : answer) bytes += m.ByteSizeLong();
    wire.push_back(bytes);
    if (c.encoding == v1::DELTA_ENCODING_SIMPLICES || c.max_bytes == 4096) {
      ASSERT_GT(answer.size(), 1u);
    }
    const size_t limit = c.max_bytes ? c.max_bytes : 64 << 10;
    for (const v1::RefineResponse& m : answer) {
      EXPECT_LE(m.ByteSizeLong(), limit);
      EXPECT_EQ(m.request_id(), 7u);
      EXPECT_EQ(m.version(), 2u);
    }
    EXPECT_EQ(answer[0].status().code(), 0) << answer[0].status().message();
    EXPECT_EQ(answer[0].counts().simplices(), 6u * 4096);  // the uniform level-4 Kuhn mesh
    removed.push_back(PartsOf(answer, true));
    added.push_back(PartsOf(answer, false));
    EXPECT_EQ(removed.back().size(), 6u * 4);
    EXPECT_EQ(added.back().size(), 6u * 4096 * 4);
    EXPECT_EQ(removed.back(), removed[0]);
    EXPECT_EQ(added.back(), added[0]);
  }
  // The records are the compact form: here about 1 byte per tetrahedron
  // against some 50 as coordinates.
  EXPECT_LT(wire[3] * 10, wire[0]) << wire[3] << " bytes as records, " << wire[0] << " as simplices";
  // The client library's RefineSession::Read merges an answer into one
  // response, expanding records.
  v1::RefineRequest r = box_request("e");
  r.set_delta_encoding(v1::DELTA_ENCODING_DIAMONDS);
  ASSERT_TRUE(Create("e", 3, 5, v1::MESH_KIND_DIAMONDS).ok());
  client::ClientOptions options;
  options.auth_token = "s3cret";
  absl::StatusOr<client::MeshClient> c =
      client::MeshClient::Connect(absl::StrCat("127.0.0.1:", port_), options);
  ASSERT_TRUE(c.ok()) << c.status();
  absl::StatusOr<std::vector<v1::RefineResponse>> merged = c->RefineAll({r});
  ASSERT_TRUE(merged.ok()) << merged.status();
  ASSERT_EQ(merged->size(), 1u);
  EXPECT_TRUE((*merged)[0].last());
  EXPECT_EQ((*merged)[0].version(), 2u);
  EXPECT_EQ(PartsOf(*merged, false), added[0]);
  EXPECT_EQ(PartsOf(*merged, true), removed[0]);
}

// counts_only: one message with the version and counts, without the parts.
TEST_F(ServiceTest, CountsOnlyAnswersInOneMessage) {
  ASSERT_TRUE(Create("s", 3, 5, v1::MESH_KIND_DIAMONDS).ok());
  v1::RefineRequest r;
  r.set_name("s");
  for (double v : {0.0, 0.0, 0.0}) r.mutable_refine_box()->mutable_box()->add_lo(v);
  for (double v : {1.0, 1.0, 1.0}) r.mutable_refine_box()->mutable_box()->add_hi(v);
  r.mutable_refine_box()->set_level(4);
  r.set_counts_only(true);
  const std::vector<v1::RefineResponse> answer = ReadAnswer(*stub_, Ctx(), r);
  ASSERT_EQ(answer.size(), 1u);
  const v1::RefineResponse& done = answer[0];
  EXPECT_EQ(done.status().code(), grpc::StatusCode::OK) << done.status().message();
  EXPECT_EQ(done.version(), 2u);
  EXPECT_EQ(done.counts().simplices(), 6u * 4096);
  EXPECT_EQ(done.removed().coords_size(), 0);
  EXPECT_EQ(done.added().coords_size(), 0);
  EXPECT_LT(done.ByteSizeLong(), size_t{1024});
}

// A bad max_response_bytes or delta_encoding is refused, naming the field,
// and changes nothing.
TEST_F(ServiceTest, BadAnswerOptionsAreRefused) {
  ASSERT_TRUE(Create("s", 3, 5, v1::MESH_KIND_DIAMONDS).ok());
  v1::RefineRequest r;
  r.set_name("s");
  for (double v : {0.5, 0.5, 0.5}) r.mutable_refine_point()->add_point(v);
  r.mutable_refine_point()->set_level(2);
  v1::RefineRequest small = r;
  small.set_max_response_bytes(100);
  v1::RefineRequest unknown = r;
  unknown.set_delta_encoding(static_cast<v1::DeltaEncoding>(9));
  for (const auto& [req, field] : {std::pair{small, "max_response_bytes"},
                                   std::pair{unknown, "delta_encoding"}}) {
    const std::vector<v1::RefineResponse> answer = ReadAnswer(*stub_, Ctx(), req);
    ASSERT_EQ(answer.size(), 1u);
    EXPECT_EQ(answer[0].status().code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(answer[0].status().message().find(field), std::string::npos)
        << answer[0].status().message();
    EXPECT_EQ(answer[0].version(), 1u);
  }
}

// Every dimension and both kinds at the finest level the vertex packing
// allows: created at the limit (one more is refused, naming the limit),
// refined at the domain's corners and centre down to the finest cells,
// every request committed, and the stored mesh conforming and of volume 1.
// (2D CUBES at level 30 used to commit a mesh of a quarter of the domain
// and then fail every split.) The targets are those of
// finest_level_test.cc: all corners and the centre in d <= 4; in 5D the
// corners 0...0 and 1...1; in 6D the corner 1...1 (4.9M simplices for
// CUBES), since the edge-balance ripple grows as 3^d.
class FinestLevelTest : public ServiceTest,
                        public ::testing::WithParamInterface<std::tuple<int, v1::MeshKind>> {};

TEST_P(FinestLevelTest, RefinedAtCornersAndCentre) {
  Stop();
  Start(/*max_cells=*/8'000'000);
  // Refine responses of the finer levels pass gRPC's default 4 MiB.
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(-1);
  channel_ = grpc::CreateCustomChannel(absl::StrCat("127.0.0.1:", port_), grpc::InsecureChannelCredentials(),
                                       args);
  stub_ = v1::MeshService::NewStub(channel_);
  const auto [d, kind] = GetParam();
  const bool cubes = kind == v1::MESH_KIND_CUBES;
  const int N = cubes ? MaxLevel(d) : MaxGridLevel(d);
  const int finest = cubes ? N : N - 1;  // the finest refine_point level
  const std::string name = absl::StrCat(cubes ? "c" : "d", d);
  SCOPED_TRACE(name);
  grpc::Status st = Create(name + "-over", d, N + 1, kind, v1::STORAGE_FORM_DIAMOND);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find(absl::StrCat("[1, ", N, "]")), std::string::npos)
      << st.error_message();
  v1::Mesh m;
  ASSERT_TRUE(Create(name, d, N, kind, v1::STORAGE_FORM_DIAMOND, "", &m).ok());
  std::vector<std::vector<double>> targets;
  for (unsigned j = 0; j < (1u << d); ++j) {
    const unsigned all = (1u << d) - 1;
    if ((d == 5 && j != 0 && j != all) || (d == 6 && j != all)) continue;
    std::vector<double> x(d);
    for (int k = 0; k < d; ++k) x[k] = (j >> k) & 1u ? 1.0 : 0.0;
    targets.push_back(x);
  }
  if (d <= 4) targets.push_back(std::vector<double>(d, 0.5));
  // One request per level, so that each answer stays small.
  std::vector<v1::RefineRequest> reqs;
  for (const auto& x : targets) {
    for (int level = 1; level <= finest; ++level) {
      v1::RefineRequest r;
      r.set_name(name);
      for (double v : x) r.mutable_refine_point()->add_point(v);
      r.mutable_refine_point()->set_level(level);
      reqs.push_back(r);
    }
  }
  const std::vector<v1::RefineResponse> out = RefineAll(reqs);
  ASSERT_EQ(out.size(), reqs.size());
  uint64_t version = m.version();
  for (size_t i = 0; i < out.size(); ++i) {
    ASSERT_EQ(out[i].status().code(), 0) << reqs[i].ShortDebugString() << ": " << out[i].status().message();
    // Every level towards the first target changes the mesh: the
    // leaf holding it reaches the finest level with the last.
    if (i < static_cast<size_t>(finest)) {
      EXPECT_EQ(out[i].version(), version + 1) << reqs[i].ShortDebugString();
    } else {
      EXPECT_GE(out[i].version(), version);
    }
    version = out[i].version();
  }
  const SimplexMesh mesh = ExtractMesh(name, d, m.grid(), &st);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(mesh.num_simplices(), out.back().counts().simplices());
  EXPECT_TRUE(CheckConforming(mesh).ok()) << CheckConforming(mesh);
  EXPECT_TRUE(CheckVolume(mesh).ok()) << CheckVolume(mesh);
}

INSTANTIATE_TEST_SUITE_P(Dims, FinestLevelTest,
                         ::testing::Combine(::testing::Range(2, 7),
                                            ::testing::Values(v1::MESH_KIND_CUBES, v1::MESH_KIND_DIAMONDS)),
                         [](const auto& info) {
                           return absl::StrCat(std::get<1>(info.param) == v1::MESH_KIND_CUBES ? "Cubes" : "Diamonds",
                                               "D", std::get<0>(info.param));
                         });

// A commit whose change breaks the mesh's invariants answers INTERNAL and
// stores nothing; the mesh then goes on as before.
TEST_F(ServiceTest, CorruptChangeIsRefused) {
  ASSERT_TRUE(Create("k", 2, 6, v1::MESH_KIND_CUBES).ok());
  std::shared_ptr<MeshState> state = *service_->FindForTesting("k");
  // Drop the first added part: the mesh would lose its simplices.
  state->SetCommitHookForTesting([](std::vector<RecordChange>& changes) {
    for (auto& rc : changes) {
      for (size_t b = 0; b < rc.new_mask.size(); ++b) {
        const uint8_t gained = rc.new_mask[b] & ~rc.old_mask[b];
        if (gained) {
          rc.new_mask[b] &= static_cast<uint8_t>(~(gained & -gained));
          return;
        }
      }
    }
  });
  v1::RefineRequest r;
  r.set_name("k");
  r.mutable_refine_point()->add_point(0.3);
  r.mutable_refine_point()->add_point(0.3);
  r.mutable_refine_point()->set_level(3);
  std::vector<v1::RefineResponse> out = RefineAll({r});
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].status().code(), grpc::StatusCode::INTERNAL);
  EXPECT_NE(out[0].status().message().find("volume"), std::string::npos) << out[0].status().message();
  EXPECT_EQ(out[0].version(), 1u);
  grpc::Status st;
  SimplexMesh mesh = ExtractMesh("k", 2, 7, &st);
  ASSERT_TRUE(st.ok());
  EXPECT_EQ(mesh.num_simplices(), 2u);  // the root cube, as before
  state->SetCommitHookForTesting(nullptr);
  out = RefineAll({r});
  ASSERT_EQ(out.size(), 1u);
  ASSERT_EQ(out[0].status().code(), 0) << out[0].status().message();
  EXPECT_EQ(out[0].version(), 2u);
  mesh = ExtractMesh("k", 2, 7, &st);
  ASSERT_TRUE(st.ok());
  EXPECT_TRUE(CheckConforming(mesh).ok());
  EXPECT_TRUE(CheckVolume(mesh).ok());
}

// coarsen_diamond on a cube that is a leaf, or lies inside one, says so.
TEST_F(ServiceTest, CoarsenMessagesSayWhatIsTrue) {
  ASSERT_TRUE(Create("m", 3, 4, v1::MESH_KIND_CUBES).ok());
  auto coarsen = [&](const Point& c) {
    v1::RefineRequest r;
    r.set_name("m");
    for (int k = 0; k < 3; ++k) r.mutable_coarsen_diamond()->add_centre(c[k]);
    return RefineAll({r}).at(0).status();
  };
  // The root of a fresh mesh (grid 5: its centre is 16, 16, 16).
  v1::RequestStatus s = coarsen({16, 16, 16});
  EXPECT_EQ(s.code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_EQ(s.message(), "cube level 0 position 0 0 0 is a leaf: it has no children to merge");
  // A level-2 cube inside the leaf root.
  s = coarsen({12, 12, 12});
  EXPECT_EQ(s.code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_EQ(s.message(),
            "cube level 2 position 1 1 1 is not in the mesh: it lies inside the leaf cube level 0 "
            "position 0 0 0");
  // After one split, a level-1 leaf.
  v1::RefineRequest split;
  split.set_name("m");
  for (uint32_t v : {16u, 16u, 16u}) split.mutable_refine_diamond()->add_centre(v);
  ASSERT_EQ(RefineAll({split}).at(0).status().code(), 0);
  s = coarsen({24, 24, 24});
  EXPECT_EQ(s.code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_EQ(s.message(), "cube level 1 position 1 1 1 is a leaf: it has no children to merge");
  // And the root's children are leaves now: it merges.
  s = coarsen({16, 16, 16});
  EXPECT_EQ(s.code(), 0) << s.message();
}

// What a version names is one state, its field included: after a new field
// is uploaded, an older version's values and level of detail are still
// those of the field it had.
TEST_F(ServiceTest, OldVersionsKeepTheirField) {
  const int d = 3, N = 4;
  v1::Mesh m;
  ASSERT_TRUE(Create("f", d, N, v1::MESH_KIND_DIAMONDS, v1::STORAGE_FORM_DIAMOND, "sphere", &m).ok());
  v1::RefineRequest r;
  r.set_name("f");
  r.mutable_refine_to_error()->set_epsilon(0.02);
  r.mutable_refine_to_error()->set_relative(true);
  std::vector<v1::RefineResponse> out = RefineAll({r});
  ASSERT_EQ(out.at(0).status().code(), 0) << out[0].status().message();
  const uint64_t v2 = out[0].version();
  ASSERT_EQ(v2, 2u);
  auto extract = [&](uint64_t version, bool values, double lod) {
    v1::ExtractRequest er;
    er.set_name("f");
    er.set_version(version);
    er.set_with_values(values);
    er.set_lod_error(lod);
    grpc::Status st;
    std::vector<std::string> msgs;
    for (const auto& x : Extract(er, &st)) {
      EXPECT_EQ(x.version(), version);
      msgs.push_back(x.simplices().SerializeAsString());
    }
    EXPECT_TRUE(st.ok()) << st.error_message();
    return msgs;
  };
  const double lod = 0.05;
  const auto values_before = extract(v2, true, 0);
  const auto lod_before = extract(v2, true, lod);
  // A new field: zero everywhere, so values and errors differ from the sphere's.
  const int64_t side = (int64_t{1} << N) + 1;
  v1::UploadVolumeResponse vr;
  ASSERT_TRUE(UploadVolume("f", {side, side, side}, std::vector<float>(side * side * side, 0.0f), &vr).ok());
  const uint64_t v3 = vr.mesh().version();
  ASSERT_EQ(v3, 3u);
  EXPECT_EQ(extract(v2, true, 0), values_before);
  EXPECT_EQ(extract(v2, true, lod), lod_before);
  // The current version has the new field: not the old answers.
  EXPECT_NE(extract(v3, true, 0), values_before);
  EXPECT_NE(extract(v3, true, lod), lod_before);
  // The version of the initial field, too, after a second upload.
  ASSERT_TRUE(UploadVolume("f", {side, side, side}, std::vector<float>(side * side * side, 1.0f), &vr).ok());
  EXPECT_EQ(extract(v2, true, 0), values_before);
  EXPECT_EQ(extract(v2, true, lod), lod_before);
}

// Several meshes under a memory budget: after every request the open
// meshes hold at most the budget plus the most recently used mesh, the
// others are evicted, and every answer and extraction stays right.
TEST_F(ServiceTest, MemoryBudgetIsHonouredWithSeveralMeshes) {
  for (const size_t budget : {size_t{1}, size_t{400'000}}) {
    SCOPED_TRACE(budget);
    Stop();
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    Start(2'000'000, size_t{64} << 20, budget);
    const int d = 3;
    std::vector<std::string> names;
    for (int i = 0; i < 4; ++i) {
      const bool cubes = i % 2 == 0;
      names.push_back(absl::StrCat("b", i));
      ASSERT_TRUE(Create(names.back(), d, cubes ? 5 : 6, cubes ? v1::MESH_KIND_CUBES : v1::MESH_KIND_DIAMONDS,
                         v1::STORAGE_FORM_DIAMOND, "sphere")
                      .ok());
    }
    std::mt19937 rng(11);
    size_t evictions_seen = 0;
    for (int round = 0; round < 3; ++round) {
      for (const std::string& name : names) {
        v1::RefineRequest r;
        r.set_name(name);
        for (int k = 0; k < d; ++k) r.mutable_refine_point()->add_point(std::uniform_real_distribution<double>(0, 1)(rng));
        r.mutable_refine_point()->set_level(4 + round / 2);
        const std::vector<v1::RefineResponse> out = RefineAll({r});
        ASSERT_EQ(out.size(), 1u);
        ASSERT_EQ(out[0].status().code(), 0) << out[0].status().message();
        const size_t mine = (*service_->FindForTesting(name))->ResidentBytes();
        EXPECT_GT(mine, 0u);
        size_t others = 0;
        for (const std::string& other : names) {
          if (other == name) continue;
          const size_t b = (*service_->FindForTesting(other))->ResidentBytes();
          others += b;
          evictions_seen += b == 0;
        }
        EXPECT_LE(others, budget);
        EXPECT_EQ(service_->ResidentBytes(), mine + others);
        // Extract with values (loads the field) and check the mesh.
        v1::ExtractRequest er;
        er.set_name(name);
        er.set_with_values(true);
        grpc::Status st;
        uint64_t simplices = 0, values = 0;
        for (const auto& m : Extract(er, &st)) {
          simplices += m.simplices().coords_size() / (d * (d + 1));
          values += m.simplices().values_size();
        }
        ASSERT_TRUE(st.ok()) << st.error_message();
        EXPECT_EQ(simplices, out[0].counts().simplices());
        EXPECT_EQ(values, simplices * (d + 1));
        const v1::Mesh desc = *(*service_->FindForTesting(name))->Descriptor();
        const SimplexMesh mesh = ExtractMesh(name, d, desc.grid(), &st);
        ASSERT_TRUE(st.ok());
        EXPECT_TRUE(CheckConforming(mesh).ok()) << CheckConforming(mesh);
        EXPECT_EQ(mesh.num_simplices(), desc.counts().simplices());
        EXPECT_EQ(mesh.num_vertices(), desc.counts().vertices());
      }
    }
    EXPECT_GT(evictions_seen, 0u);
  }
}

// grpc.reflection.v1, as newer clients ask for it first: the services, a
// symbol's file with its dependencies, errors as NOT_FOUND; no token needed.
TEST_F(ServiceTest, ReflectionV1) {
  namespace rv1 = grpc::reflection::v1;
  auto stub = rv1::ServerReflection::NewStub(channel_);
  grpc::ClientContext ctx;  // no token
  auto stream = stub->ServerReflectionInfo(&ctx);
  rv1::ServerReflectionRequest list, symbol, missing;
  list.set_list_services("");
  symbol.set_file_containing_symbol("diamesh.v1.MeshService");
  missing.set_file_containing_symbol("diamesh.v1.NoSuchThing");
  for (const auto* r : {&list, &symbol, &missing}) ASSERT_TRUE(stream->Write(*r));
  stream->WritesDone();
  std::vector<rv1::ServerReflectionResponse> out;
  rv1::ServerReflectionResponse resp;
  while (stream->Read(&resp)) out.push_back(resp);
  ASSERT_TRUE(stream->Finish().ok());
  ASSERT_EQ(out.size(), 3u);
  std::set<std::string> services;
  for (const auto& s : out[0].list_services_response().service()) services.insert(s.name());
  EXPECT_TRUE(services.contains("diamesh.v1.MeshService"));
  EXPECT_TRUE(services.contains("grpc.reflection.v1.ServerReflection"));
  ASSERT_TRUE(out[1].has_file_descriptor_response());
  ASSERT_GE(out[1].file_descriptor_response().file_descriptor_proto_size(), 1);
  google::protobuf::FileDescriptorProto file;
  ASSERT_TRUE(file.ParseFromString(out[1].file_descriptor_response().file_descriptor_proto(0)));
  EXPECT_EQ(file.name(), "diamesh/v1/mesh_service.proto");
  EXPECT_EQ(file.package(), "diamesh.v1");
  ASSERT_GE(file.service_size(), 1);
  EXPECT_EQ(file.service(0).name(), "MeshService");
  EXPECT_EQ(out[1].original_request().file_containing_symbol(), "diamesh.v1.MeshService");
  EXPECT_EQ(out[2].error_response().error_code(), grpc::StatusCode::NOT_FOUND);
}

}  // namespace
}  // namespace diamesh::server
