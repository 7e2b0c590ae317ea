// End-to-end tests of diameshd (DIAMESHD) through the client library and
// the CLI (DIAMESH_CLI): every RPC with good and bad input, the meshes
// compared exactly with the offline computations of core/.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/bisection/triangulate.h"
#include "core/cubes/balance.h"
#include "core/cubes/cube_mesh_generators.h"
#include "core/cubes/size_estimate.h"
#include "core/encoding/diamond_encoding.h"
#include "core/field/synthetic_fields.h"
#include "core/io/cubes_format.h"
#include "core/io/simplices_format.h"
#include "core/util/sort_prefix.h"
#include "google/protobuf/descriptor.pb.h"
#include "grpc/reflection/v1/reflection.grpc.pb.h"
#include "tests/server/service_fixture.h"

namespace diamesh::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// A server per test, on a fresh data directory.
class ServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = MakeTempDir("diamesh_service");
    ASSERT_FALSE(dir_.empty());
    StartServer({});
  }
  void TearDown() override {
    server_.Kill(SIGKILL);
    if (!HasFailure()) fs::remove_all(dir_);
  }

  // (Re)starts the server on the same data directory with these flags.
  void StartServer(const std::vector<std::string>& flags,
                   std::optional<std::string> token = std::nullopt) {
    server_.Kill(SIGKILL);
    absl::Status st = server_.Start(dir_ + "/data", dir_ + "/server.log", flags, 0, token);
    ASSERT_TRUE(st.ok()) << st;
    absl::StatusOr<MeshClient> c = server_.Client(token);
    ASSERT_TRUE(c.ok()) << c.status();
    client_ = std::make_unique<MeshClient>(*c);
  }

  MeshClient& c() { return *client_; }

  absl::StatusOr<v1::Mesh> Create(const std::string& name, int d, int level, v1::MeshKind kind,
                                  v1::StorageForm storage = v1::STORAGE_FORM_DIAMOND,
                                  const std::string& field = "") {
    v1::CreateMeshRequest r = client::CreateMeshRequestOf(name, d, level, kind, storage,
                                                          field == "uploaded" ? "" : field);
    if (field == "uploaded") r.mutable_field()->mutable_uploaded();
    return c().CreateMesh(r);
  }

  absl::StatusOr<client::ExtractedMesh> Extract(
      const std::string& name, v1::ExtractSource source = v1::EXTRACT_SOURCE_DIAMOND,
      uint64_t version = 0, const v1::Box* box = nullptr, uint32_t chunk = 0,
      bool values = false, double lod = 0,
      v1::VertexEncoding encoding = v1::VERTEX_ENCODING_UNSPECIFIED) {
    v1::ExtractRequest r;
    r.set_name(name);
    r.set_source(source);
    r.set_version(version);
    if (box) *r.mutable_box() = *box;
    r.set_chunk_simplices(chunk);
    r.set_with_values(values);
    r.set_lod_error(lod);
    r.set_vertex_encoding(encoding);
    return c().ExtractToMesh(r);
  }

  absl::StatusOr<SimplexSet> ExtractSet(const std::string& name,
                                        v1::ExtractSource source = v1::EXTRACT_SOURCE_DIAMOND,
                                        uint64_t version = 0) {
    absl::StatusOr<client::ExtractedMesh> m = Extract(name, source, version);
    if (!m.ok()) return m.status();
    SimplexSet s = SetOf(m->mesh);
    if (HasDuplicates(s)) return absl::InternalError("Extract returned a simplex twice");
    return s;
  }

  // What a bad request must not change: the descriptor and the simplices.
  struct Snapshot {
    v1::Mesh mesh;
    SimplexSet simplices;
  };
  absl::StatusOr<Snapshot> Take(const std::string& name) {
    Snapshot s;
    absl::StatusOr<v1::Mesh> m = c().GetMesh(name);
    if (!m.ok()) return m.status();
    s.mesh = *m;
    absl::StatusOr<SimplexSet> set = ExtractSet(name);
    if (!set.ok()) return set.status();
    s.simplices = std::move(*set);
    return s;
  }
  void ExpectUnchanged(const Snapshot& before, const std::string& what) {
    SCOPED_TRACE(what);
    absl::StatusOr<Snapshot> now = Take(before.mesh.name());
    ASSERT_TRUE(now.ok()) << now.status();
    EXPECT_EQ(now->mesh.version(), before.mesh.version());
    EXPECT_EQ(now->mesh.SerializeAsString(), before.mesh.SerializeAsString())
        << now->mesh.ShortDebugString() << "\nvs\n"
        << before.mesh.ShortDebugString();
    EXPECT_TRUE(now->simplices == before.simplices)
        << now->simplices.size() << " simplices vs " << before.simplices.size();
  }

  std::string dir_;
  ServerProcess server_{DIAMESHD};
  std::unique_ptr<MeshClient> client_;
};

SimplexSet RootCubeSet(int d, int grid) {
  CubeMesh root;
  root.dim = d;
  root.cubes.push_back(Cube{});
  TriangulateOptions o;
  o.grid = grid;
  return SetOf(*Triangulate(root, o));
}

void ExpectConforming(const SimplexMesh& m) {
  EXPECT_OK(CheckConforming(m));
  EXPECT_OK(CheckOrientation(m));
  EXPECT_OK(CheckVolume(m));
}

// ------------------------------------------------------------ health, create

TEST_F(ServiceTest, HealthIsServing) {
  absl::StatusOr<HealthStatus> h = c().Health();
  ASSERT_TRUE(h.ok()) << h.status();
  EXPECT_EQ(*h, grpc::health::v1::HealthCheckResponse::SERVING);
}

// diameshd answers server reflection as grpc.reflection.v1 (what newer
// tools ask for first) and as v1alpha, without a token. The two protocols'
// messages are the same on the wire, so the v1 types serve for both.
TEST_F(ServiceTest, ReflectionAnswersV1AndV1alpha) {
  namespace rv1 = grpc::reflection::v1;
  auto channel = grpc::CreateChannel(server_.address(), grpc::InsecureChannelCredentials());
  for (const char* method : {"/grpc.reflection.v1.ServerReflection/ServerReflectionInfo",
                             "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo"}) {
    SCOPED_TRACE(method);
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
    const grpc::internal::RpcMethod rpc(method, grpc::internal::RpcMethod::BIDI_STREAMING, channel);
    std::unique_ptr<grpc::ClientReaderWriter<rv1::ServerReflectionRequest, rv1::ServerReflectionResponse>>
        stream(grpc::internal::ClientReaderWriterFactory<rv1::ServerReflectionRequest,
                                                         rv1::ServerReflectionResponse>::Create(channel.get(),
                                                                                                rpc, &ctx));
    rv1::ServerReflectionRequest list, symbol;
    list.set_list_services("");
    symbol.set_file_containing_symbol("diamesh.v1.RefineRequest");
    ASSERT_TRUE(stream->Write(list));
    ASSERT_TRUE(stream->Write(symbol));
    stream->WritesDone();
    std::vector<rv1::ServerReflectionResponse> out;
    rv1::ServerReflectionResponse resp;
    while (stream->Read(&resp)) out.push_back(resp);
    const grpc::Status st = stream->Finish();
    ASSERT_TRUE(st.ok()) << st.error_code() << " " << st.error_message();
    ASSERT_EQ(out.size(), 2u);
    std::set<std::string> services;
    for (const auto& x : out[0].list_services_response().service()) services.insert(x.name());
    EXPECT_THAT(services, ::testing::IsSupersetOf({"diamesh.v1.MeshService", "grpc.health.v1.Health",
                                                   "grpc.reflection.v1.ServerReflection",
                                                   "grpc.reflection.v1alpha.ServerReflection"}));
    ASSERT_GE(out[1].file_descriptor_response().file_descriptor_proto_size(), 1);
    google::protobuf::FileDescriptorProto file;
    ASSERT_TRUE(file.ParseFromString(out[1].file_descriptor_response().file_descriptor_proto(0)));
    EXPECT_EQ(file.package(), "diamesh.v1");
  }
}

TEST_F(ServiceTest, CreateMeshDescribesAnUnrefinedMesh) {
  for (int d : {2, 3, 4}) {
    SCOPED_TRACE(d);
    const std::string cubes = absl::StrCat("cubes", d), diamonds = absl::StrCat("diamonds", d);
    ASSERT_OK_AND_ASSIGN(v1::Mesh m, Create(cubes, d, 4, v1::MESH_KIND_CUBES));
    EXPECT_EQ(m.name(), cubes);
    EXPECT_EQ(m.dim(), d);
    EXPECT_EQ(m.max_level(), 4);
    EXPECT_EQ(m.kind(), v1::MESH_KIND_CUBES);
    EXPECT_EQ(m.storage(), v1::STORAGE_FORM_DIAMOND);
    EXPECT_EQ(m.version(), 1u);
    EXPECT_EQ(m.grid(), 5);
    EXPECT_EQ(m.counts().cubes(), 1u);
    EXPECT_EQ(m.counts().simplices(), static_cast<uint64_t>(Factorial(d)));
    EXPECT_EQ(m.counts().vertices(), uint64_t{1} << d);
    EXPECT_FALSE(m.has_field_samples());
    ASSERT_OK_AND_ASSIGN(SimplexSet s, ExtractSet(cubes));
    EXPECT_TRUE(s == RootCubeSet(d, 5));

    ASSERT_OK_AND_ASSIGN(v1::Mesh h, Create(diamonds, d, 4, v1::MESH_KIND_DIAMONDS));
    EXPECT_EQ(h.kind(), v1::MESH_KIND_DIAMONDS);
    EXPECT_EQ(h.grid(), 4);
    EXPECT_EQ(h.version(), 1u);
    EXPECT_EQ(h.counts().refined_diamonds(), 0u);
    EXPECT_EQ(h.counts().diamonds(), 1u);
    EXPECT_EQ(h.counts().simplices(), static_cast<uint64_t>(Factorial(d)));
    ASSERT_OK_AND_ASSIGN(SimplexSet t, ExtractSet(diamonds));
    EXPECT_TRUE(t == ExpectedDiamonds(*DiamondHierarchy::Create(d, 4)));
    ASSERT_OK_AND_ASSIGN(v1::Mesh got, c().GetMesh(diamonds));
    EXPECT_EQ(got.SerializeAsString(), h.SerializeAsString());
  }
  // Storage UNSPECIFIED is DIAMOND.
  v1::CreateMeshRequest r;
  r.set_name("unspecified");
  r.set_dim(3);
  r.set_max_level(3);
  r.set_kind(v1::MESH_KIND_DIAMONDS);
  ASSERT_OK_AND_ASSIGN(v1::Mesh u, c().CreateMesh(r));
  EXPECT_THAT(u.storage(), ::testing::AnyOf(v1::STORAGE_FORM_UNSPECIFIED,
                                            v1::STORAGE_FORM_DIAMOND));
  // A synthetic field has its samples from the start.
  ASSERT_OK_AND_ASSIGN(v1::Mesh f, Create("sphere", 3, 4, v1::MESH_KIND_DIAMONDS,
                                          v1::STORAGE_FORM_BOTH, "sphere"));
  EXPECT_TRUE(f.has_field_samples());
  EXPECT_EQ(f.field().synthetic().kind(), "sphere");
  EXPECT_EQ(f.storage(), v1::STORAGE_FORM_BOTH);
  ASSERT_OK_AND_ASSIGN(v1::Mesh up, Create("uploaded", 3, 4, v1::MESH_KIND_DIAMONDS,
                                           v1::STORAGE_FORM_DIAMOND, "uploaded"));
  EXPECT_TRUE(up.field().has_uploaded());
  EXPECT_FALSE(up.has_field_samples());
}

TEST_F(ServiceTest, CreateMeshRejectsBadInputAndCreatesNothing) {
  struct Bad {
    std::string what;
    std::string name;
    int d, level;
    v1::MeshKind kind;
    std::string field;
  };
  const std::vector<Bad> bad = {
      {"d = 1", "a", 1, 3, v1::MESH_KIND_CUBES, ""},
      {"d = 7", "a", 7, 3, v1::MESH_KIND_CUBES, ""},
      {"d = 0", "a", 0, 3, v1::MESH_KIND_DIAMONDS, ""},
      {"d = -2", "a", -2, 3, v1::MESH_KIND_DIAMONDS, ""},
      {"level -1", "a", 3, -1, v1::MESH_KIND_CUBES, ""},
      {"cube level above MaxLevel(3)", "a", 3, MaxLevel(3) + 1, v1::MESH_KIND_CUBES, ""},
      {"grid above MaxGridLevel(3)", "a", 3, MaxGridLevel(3) + 1, v1::MESH_KIND_DIAMONDS, ""},
      {"cube level above MaxLevel(2)", "a", 2, MaxLevel(2) + 1, v1::MESH_KIND_CUBES, ""},
      {"diamond grid 0", "a", 3, 0, v1::MESH_KIND_DIAMONDS, ""},
      {"kind unspecified", "a", 3, 3, v1::MESH_KIND_UNSPECIFIED, ""},
      {"empty name", "", 3, 3, v1::MESH_KIND_CUBES, ""},
      {"name with a space", "a b", 3, 3, v1::MESH_KIND_CUBES, ""},
      {"name with a slash", "a/b", 3, 3, v1::MESH_KIND_CUBES, ""},
      {"name of 129 characters", std::string(129, 'x'), 3, 3, v1::MESH_KIND_CUBES, ""},
      {"unknown synthetic field", "a", 3, 3, v1::MESH_KIND_DIAMONDS, "nope"},
  };
  for (const Bad& b : bad) {
    EXPECT_CODE(Create(b.name, b.d, b.level, b.kind, v1::STORAGE_FORM_DIAMOND, b.field),
                kInvalidArgument)
        << b.what;
  }
  ASSERT_OK_AND_ASSIGN(std::vector<v1::Mesh> all, c().ListMeshes());
  EXPECT_TRUE(all.empty()) << all.size() << " meshes after bad creates; first "
                           << all[0].ShortDebugString();
  // The limits themselves are fine.
  EXPECT_OK(StatusOf(Create(std::string(128, 'n'), 2, 3, v1::MESH_KIND_CUBES)));
  EXPECT_OK(StatusOf(Create("A-z_0.9", 3, 3, v1::MESH_KIND_CUBES)));
}

TEST_F(ServiceTest, CreateTwiceIsAlreadyExistsAndKeepsTheFirst) {
  ASSERT_OK_AND_ASSIGN(v1::Mesh m, Create("m", 3, 4, v1::MESH_KIND_DIAMONDS));
  ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> r,
                       c().RefineAll({DiamondRequest("m", 3, Point{8, 8, 8}, false, 1)}));
  ASSERT_OK(RequestStatusToAbsl(r[0].status()));
  ASSERT_OK_AND_ASSIGN(Snapshot before, Take("m"));
  EXPECT_CODE(Create("m", 3, 4, v1::MESH_KIND_DIAMONDS), kAlreadyExists);
  EXPECT_CODE(Create("m", 2, 6, v1::MESH_KIND_CUBES), kAlreadyExists);
  ExpectUnchanged(before, "after create twice");
}

// --------------------------------------------------- get, list, delete

TEST_F(ServiceTest, GetListDeleteAndNotFound) {
  EXPECT_CODE(c().GetMesh("nothing"), kNotFound);
  EXPECT_CODE(c().DeleteMesh("nothing"), kNotFound);
  EXPECT_CODE(c().Stats("nothing"), kNotFound);
  EXPECT_CODE(Extract("nothing"), kNotFound);
  CubeMesh root;
  root.dim = 3;
  root.cubes.push_back(Cube{});
  EXPECT_CODE(c().UploadCubes("nothing", root), kNotFound);
  EXPECT_CODE(c().UploadVolume("nothing", {2, 2, 2}, std::vector<float>(8, 1.0f)), kNotFound);
  ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> r,
                       c().RefineAll({PointRequest("nothing", {0.3, 0.3, 0.3}, 2, 7)}));
  EXPECT_EQ(r[0].request_id(), 7u);
  EXPECT_CODE(RequestStatusToAbsl(r[0].status()), kNotFound);

  ASSERT_OK_AND_ASSIGN(v1::Mesh a, Create("a", 3, 4, v1::MESH_KIND_CUBES));
  ASSERT_OK_AND_ASSIGN(v1::Mesh b, Create("b", 2, 5, v1::MESH_KIND_DIAMONDS));
  ASSERT_OK_AND_ASSIGN(std::vector<v1::Mesh> all, c().ListMeshes());
  std::set<std::string> names;
  for (const v1::Mesh& m : all) names.insert(m.name());
  EXPECT_EQ(names, (std::set<std::string>{"a", "b"}));
  for (const v1::Mesh& m : all) {
    EXPECT_EQ(m.SerializeAsString(), (m.name() == "a" ? a : b).SerializeAsString());
  }
  ASSERT_OK(c().DeleteMesh("a"));
  EXPECT_CODE(c().GetMesh("a"), kNotFound);
  EXPECT_CODE(Extract("a"), kNotFound);
  EXPECT_CODE(c().DeleteMesh("a"), kNotFound);
  ASSERT_OK_AND_ASSIGN(all, c().ListMeshes());
  ASSERT_EQ(all.size(), 1u);
  EXPECT_EQ(all[0].name(), "b");
  // The name is free again, and the new mesh starts afresh.
  ASSERT_OK_AND_ASSIGN(v1::Mesh a2, Create("a", 2, 3, v1::MESH_KIND_DIAMONDS));
  EXPECT_EQ(a2.version(), 1u);
  EXPECT_EQ(a2.dim(), 2);
  ASSERT_OK_AND_ASSIGN(SimplexSet s, ExtractSet("a"));
  EXPECT_TRUE(s == ExpectedDiamonds(*DiamondHierarchy::Create(2, 3)));
}

// --------------------------------------------------------------- upload

class UploadCubesTest : public ServiceTest, public ::testing::WithParamInterface<int> {};

TEST_P(UploadCubesTest, ServesTheOfflineTriangulationOfTheBalancedCubes) {
  const int d = GetParam();
  const int level = d == 4 ? 3 : 4;
  const int N = level + 1;
  ASSERT_OK_AND_ASSIGN(CubeMesh cubes, GenerateCubeMesh(d, GeneratorKind::kPoint, level, 5));
  ASSERT_FALSE(IsBalanced(cubes, Connectivity::kEdge)) << "want a mesh the server balances";
  ASSERT_OK_AND_ASSIGN(v1::Mesh m, Create("m", d, N, v1::MESH_KIND_CUBES, v1::STORAGE_FORM_BOTH));
  ASSERT_OK_AND_ASSIGN(v1::UploadCubesResponse up, c().UploadCubes("m", cubes, 7));
  EXPECT_EQ(up.cubes_received(), cubes.cubes.size());
  EXPECT_EQ(up.mesh().version(), m.version() + 1);
  CubeModel model(d, N);
  model.Upload(cubes);
  EXPECT_EQ(up.mesh().counts().cubes(), model.cubes().cubes.size());
  ASSERT_OK_AND_ASSIGN(client::ExtractedMesh got, Extract("m"));
  EXPECT_EQ(got.version, up.mesh().version());
  EXPECT_EQ(got.mesh.grid, N + 1);
  ExpectConforming(got.mesh);
  const SimplexSet expected = model.Expected();
  ASSERT_FALSE(expected.empty());
  EXPECT_TRUE(SetOf(got.mesh) == expected)
      << SetOf(got.mesh).size() << " simplices served, " << expected.size() << " offline";
  EXPECT_EQ(up.mesh().counts().simplices(), expected.size());
  EXPECT_EQ(up.mesh().counts().vertices(), got.mesh.num_vertices());
  ASSERT_OK_AND_ASSIGN(SimplexSet explicit_set, ExtractSet("m", v1::EXTRACT_SOURCE_EXPLICIT));
  EXPECT_TRUE(explicit_set == expected);
  ASSERT_OK_AND_ASSIGN(v1::Mesh now, c().GetMesh("m"));
  EXPECT_EQ(now.SerializeAsString(), up.mesh().SerializeAsString());
}

INSTANTIATE_TEST_SUITE_P(Dims, UploadCubesTest, ::testing::Values(2, 3, 4));

TEST_F(ServiceTest, UploadCubesRejectsBadCubesAndChangesNothing) {
  const int d = 3, N = 4;
  ASSERT_OK_AND_ASSIGN(v1::Mesh m, Create("m", d, N, v1::MESH_KIND_CUBES, v1::STORAGE_FORM_BOTH));
  ASSERT_OK_AND_ASSIGN(CubeMesh good, GenerateCubeMesh(d, GeneratorKind::kSphere, 3, 1));
  ASSERT_OK(StatusOf(c().UploadCubes("m", good)));
  ASSERT_OK_AND_ASSIGN(Snapshot before, Take("m"));
  ASSERT_OK_AND_ASSIGN(SimplexSet explicit_before, ExtractSet("m", v1::EXTRACT_SOURCE_EXPLICIT));

  auto children = [&](const Cube& c0) {
    CubeMesh out;
    out.dim = d;
    for (unsigned j = 0; j < 8; ++j) out.cubes.push_back(ChildCube(d, c0, j));
    return out;
  };
  CubeMesh overlap = children(Cube{});
  overlap.cubes.push_back(Cube{});  // the root over its children
  CubeMesh overlap2 = children(Cube{});
  overlap2.cubes.push_back(ChildCube(d, overlap2.cubes[3], 5));  // a grandchild inside
  CubeMesh gap = children(Cube{});
  gap.cubes.pop_back();
  CubeMesh duplicate = children(Cube{});
  duplicate.cubes.push_back(duplicate.cubes[2]);
  CubeMesh too_fine;  // level N + 1 > max_level
  too_fine.dim = d;
  too_fine.cubes = {Cube{}};
  too_fine = children(Cube{});
  {
    Cube deep = too_fine.cubes[0];
    too_fine.cubes.erase(too_fine.cubes.begin());
    std::vector<Cube> todo = {deep};
    // Refine one corner chain down to level N + 1.
    while (!todo.empty()) {
      Cube cu = todo.back();
      todo.pop_back();
      for (unsigned j = 0; j < 8; ++j) {
        Cube ch = ChildCube(d, cu, j);
        if (j == 0 && ch.level < N + 1) {
          todo.push_back(ch);
        } else {
          too_fine.cubes.push_back(ch);
        }
      }
    }
  }
  ASSERT_TRUE(ValidateCubeMesh(too_fine).ok());
  CubeMesh out_of_range = children(Cube{});
  out_of_range.cubes[7].pos[0] = 2;  // position >= 2^level
  CubeMesh empty;
  empty.dim = d;

  const std::vector<std::pair<std::string, CubeMesh>> bad = {
      {"root over its children", overlap},
      {"a grandchild inside a child", overlap2},
      {"a missing child (a gap)", gap},
      {"a duplicate cube", duplicate},
      {"a cube finer than max_level", too_fine},
      {"a position out of range", out_of_range},
      {"no cubes", empty},
  };
  for (const auto& [what, cubes] : bad) {
    EXPECT_CODE(c().UploadCubes("m", cubes, 3), kInvalidArgument) << what;
    ExpectUnchanged(before, what);
  }
  // Cubes of another dimension.
  ASSERT_OK_AND_ASSIGN(CubeMesh two, GenerateCubeMesh(2, GeneratorKind::kUniform, 1));
  EXPECT_CODE(c().UploadCubes("m", two), kInvalidArgument) << "2D cubes for a 3D mesh";
  ExpectUnchanged(before, "2D cubes");

  // Malformed chunks: a count that is not a multiple of d + 1, a level past
  // the limits, no name in the first message.
  std::vector<v1::UploadCubesRequest> msgs(2);
  msgs[0].set_name("m");
  for (uint32_t v : {1u, 0u, 0u, 0u, 1u, 1u, 0u}) msgs[0].add_cubes(v);  // 7 values
  EXPECT_CODE(c().UploadCubesMessages(msgs), kInvalidArgument) << "7 values for d = 3";
  ExpectUnchanged(before, "7 values");
  msgs.assign(1, v1::UploadCubesRequest());
  msgs[0].set_name("m");
  for (uint32_t v : {1u, 0u, 0u}) msgs[0].add_cubes(v);
  EXPECT_CODE(c().UploadCubesMessages(msgs), kInvalidArgument) << "3 values for d = 3";
  ExpectUnchanged(before, "3 values");
  msgs.assign(1, v1::UploadCubesRequest());
  msgs[0].set_name("m");
  for (uint32_t v : {100u, 0u, 0u, 0u}) msgs[0].add_cubes(v);
  EXPECT_CODE(c().UploadCubesMessages(msgs), kInvalidArgument) << "level 100";
  ExpectUnchanged(before, "level 100");
  msgs.assign(1, v1::UploadCubesRequest());
  for (uint32_t v : {0u, 0u, 0u, 0u}) msgs[0].add_cubes(v);
  EXPECT_CODE(c().UploadCubesMessages(msgs), kInvalidArgument) << "no name";
  ExpectUnchanged(before, "no name");
  EXPECT_CODE(c().UploadCubesMessages({}), kInvalidArgument) << "no messages at all";
  ExpectUnchanged(before, "no messages");

  // A DIAMONDS mesh takes no cubes.
  ASSERT_OK_AND_ASSIGN(v1::Mesh h, Create("h", d, N, v1::MESH_KIND_DIAMONDS));
  ASSERT_OK_AND_ASSIGN(Snapshot hb, Take("h"));
  const absl::Status st = StatusOf(c().UploadCubes("h", good));
  EXPECT_THAT(st.code(), ::testing::AnyOf(absl::StatusCode::kFailedPrecondition,
                                          absl::StatusCode::kInvalidArgument))
      << st;
  ExpectUnchanged(hb, "cubes for a DIAMONDS mesh");
  ASSERT_OK_AND_ASSIGN(SimplexSet explicit_after, ExtractSet("m", v1::EXTRACT_SOURCE_EXPLICIT));
  EXPECT_TRUE(explicit_after == explicit_before) << "the explicit store changed";
}

// The value of the grid sample c of a volume of sides dims padded onto the
// vertex grid (grid_sampling.h).
float PaddedSample(const std::vector<int64_t>& dims, const std::vector<float>& s,
                   const Point& c, v1::Padding padding) {
  int64_t index = 0;
  bool outside = false;
  for (int k = static_cast<int>(dims.size()) - 1; k >= 0; --k) {
    int64_t ck = c[k];
    if (ck >= dims[k]) {
      outside = true;
      ck = dims[k] - 1;
    }
    index = index * dims[k] + ck;
  }
  if (outside && padding == v1::PADDING_ZERO) return 0.0f;
  if (outside && padding == v1::PADDING_MIN) return *std::min_element(s.begin(), s.end());
  return s[index];
}

TEST_F(ServiceTest, UploadVolumeGivesTheVertexValues) {
  const int d = 3, N = 3;  // a 9^3 vertex grid
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<float> u(-5.0f, 5.0f);
  struct Case {
    std::string name;
    std::vector<int64_t> dims;
    v1::Padding padding;
  };
  for (const Case& k : std::vector<Case>{{"full", {9, 9, 9}, v1::PADDING_CLAMP},
                                         {"clamp", {5, 9, 7}, v1::PADDING_CLAMP},
                                         {"zero", {9, 4, 6}, v1::PADDING_ZERO},
                                         {"min", {3, 3, 9}, v1::PADDING_MIN}}) {
    SCOPED_TRACE(k.name);
    ASSERT_OK_AND_ASSIGN(v1::Mesh m, Create(k.name, d, N, v1::MESH_KIND_DIAMONDS,
                                            v1::STORAGE_FORM_DIAMOND, "uploaded"));
    // Refine a little so there are vertices everywhere.
    std::vector<v1::RefineRequest> reqs;
    for (const Point& p : {Point{4, 4, 4}, Point{2, 2, 2}, Point{6, 2, 6}, Point{1, 1, 1}}) {
      reqs.push_back(DiamondRequest(k.name, d, p, false, reqs.size() + 1));
    }
    ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> rr, c().RefineAll(reqs));
    for (const auto& r : rr) ASSERT_OK(RequestStatusToAbsl(r.status()));
    std::vector<float> samples(k.dims[0] * k.dims[1] * k.dims[2]);
    for (float& s : samples) s = u(rng);
    ASSERT_OK_AND_ASSIGN(v1::UploadVolumeResponse up,
                         c().UploadVolume(k.name, k.dims, samples, k.padding, 100));
    EXPECT_EQ(up.samples_received(), samples.size());
    EXPECT_TRUE(up.mesh().has_field_samples());
    ASSERT_OK_AND_ASSIGN(client::ExtractedMesh got,
                         Extract(k.name, v1::EXTRACT_SOURCE_DIAMOND, 0, nullptr, 0, true));
    ASSERT_EQ(got.vertex_values.size(), got.mesh.num_vertices());
    int wrong = 0;
    for (size_t v = 0; v < got.mesh.num_vertices(); ++v) {
      const float want = PaddedSample(k.dims, samples, got.mesh.vertex(v), k.padding);
      if (got.vertex_values[v] != want && ++wrong <= 5) {
        ADD_FAILURE() << "vertex " << v << ": " << got.vertex_values[v] << " != " << want;
      }
    }
    EXPECT_EQ(wrong, 0);
  }
}

TEST_F(ServiceTest, UploadVolumeRejectsBadVolumesAndChangesNothing) {
  const int d = 3, N = 3;
  ASSERT_OK_AND_ASSIGN(v1::Mesh m, Create("m", d, N, v1::MESH_KIND_DIAMONDS,
                                          v1::STORAGE_FORM_DIAMOND, "uploaded"));
  std::vector<float> good(9 * 9 * 9, 1.5f);
  good[17] = -2.0f;
  ASSERT_OK(StatusOf(c().UploadVolume("m", {9, 9, 9}, good)));
  ASSERT_OK_AND_ASSIGN(Snapshot before, Take("m"));
  ASSERT_OK_AND_ASSIGN(client::ExtractedMesh vb,
                       Extract("m", v1::EXTRACT_SOURCE_DIAMOND, 0, nullptr, 0, true));
  auto check = [&](const std::string& what) {
    ExpectUnchanged(before, what);
    absl::StatusOr<client::ExtractedMesh> va =
        Extract("m", v1::EXTRACT_SOURCE_DIAMOND, 0, nullptr, 0, true);
    ASSERT_TRUE(va.ok()) << va.status();
    EXPECT_EQ(va->vertex_values, vb.vertex_values) << what << ": the values changed";
  };
  std::vector<float> nan = good;
  nan[5] = std::numeric_limits<float>::quiet_NaN();
  struct Bad {
    std::string what;
    std::vector<int64_t> dims;
    std::vector<float> samples;
  };
  const std::vector<Bad> bad = {
      {"too few samples", {9, 9, 9}, std::vector<float>(9 * 9 * 9 - 1, 0.0f)},
      {"too many samples", {9, 9, 9}, std::vector<float>(9 * 9 * 9 + 1, 0.0f)},
      {"2 dims for d = 3", {27, 27}, std::vector<float>(27 * 27, 0.0f)},
      {"4 dims for d = 3", {9, 9, 9, 1}, std::vector<float>(9 * 9 * 9, 0.0f)},
      {"a side of 0", {9, 0, 9}, {}},
      {"a negative side", {9, -9, 9}, std::vector<float>(9 * 9 * 9, 0.0f)},
      {"a side beyond the grid", {10, 9, 9}, std::vector<float>(10 * 9 * 9, 0.0f)},
      {"a NaN sample", {9, 9, 9}, nan},
  };
  for (const Bad& b : bad) {
    EXPECT_CODE(c().UploadVolume("m", b.dims, b.samples, v1::PADDING_CLAMP, 50),
                kInvalidArgument)
        << b.what;
    check(b.what);
  }
  std::vector<v1::UploadVolumeRequest> msgs(1);
  for (int64_t v : {9, 9, 9}) msgs[0].add_dims(v);
  msgs[0].mutable_samples()->Add(good.begin(), good.end());
  EXPECT_CODE(c().UploadVolumeMessages(msgs), kInvalidArgument) << "no name";
  check("no name");
  // A volume for a grid of another level (sides up to 2^4 + 1, or below
  // 2^2 + 2): the mesh's grid is 2^3 + 1.
  EXPECT_CODE(c().UploadVolume("m", {17, 9, 9}, std::vector<float>(17 * 81, 0.0f)),
              kInvalidArgument);
  check("a volume for grid level 4");
  // A mesh without a field spec: the contract leaves it open whether it
  // takes a volume, but it is all or nothing.
  ASSERT_OK_AND_ASSIGN(v1::Mesh plain, Create("plain", d, N, v1::MESH_KIND_DIAMONDS));
  ASSERT_OK_AND_ASSIGN(Snapshot pb, Take("plain"));
  absl::StatusOr<v1::UploadVolumeResponse> up = c().UploadVolume("plain", {9, 9, 9}, good);
  if (up.ok()) {
    EXPECT_TRUE(up->mesh().has_field_samples());
    EXPECT_EQ(up->mesh().version(), pb.mesh.version() + 1);
  } else {
    ExpectUnchanged(pb, "a volume for a mesh without an uploaded field");
  }
}

// --------------------------------------------------------------- refine

// Checks a run of responses against the offline states: expected[i] is the
// state after request i. before: the state and version before the run.
void CheckRun(const std::vector<v1::RefineRequest>& requests,
              const std::vector<v1::RefineResponse>& responses, SimplexSet before,
              uint64_t version, const std::vector<SimplexSet>& expected) {
  ASSERT_EQ(responses.size(), requests.size());
  SimplexSet state = std::move(before);
  for (size_t i = 0; i < responses.size(); ++i) {
    SCOPED_TRACE(absl::StrCat("request ", i, ": ", requests[i].ShortDebugString()));
    const v1::RefineResponse& r = responses[i];
    EXPECT_EQ(r.request_id(), requests[i].request_id());
    ASSERT_OK(RequestStatusToAbsl(r.status()));
    const bool changes = expected[i] != state;
    if (changes) {
      EXPECT_EQ(r.version(), version + 1);
    } else {
      EXPECT_EQ(r.version(), version) << "a no-op keeps the version";
      EXPECT_EQ(WireCount(r.removed()) + WireCount(r.added()), 0u) << "a no-op";
    }
    version = r.version();
    ASSERT_OK(ApplyDelta(state, r));
    EXPECT_TRUE(state == expected[i])
        << "the response's removed/added give " << state.size() << " simplices, offline "
        << expected[i].size();
    state = expected[i];
    EXPECT_EQ(r.counts().simplices(), state.size());
  }
}

class RefineCubesTest : public ServiceTest, public ::testing::WithParamInterface<int> {};

TEST_P(RefineCubesTest, ResponsesAndExtractMatchTheOfflineCubes) {
  const int d = GetParam();
  const int N = d == 2 ? 7 : d == 3 ? 5 : 3;
  ASSERT_OK_AND_ASSIGN(v1::Mesh m, Create("m", d, N, v1::MESH_KIND_CUBES, v1::STORAGE_FORM_BOTH));
  ASSERT_OK_AND_ASSIGN(CubeMesh start, GenerateCubeMesh(d, GeneratorKind::kRandom, 2, 3));
  ASSERT_OK_AND_ASSIGN(v1::UploadCubesResponse up, c().UploadCubes("m", start));
  CubeModel model(d, N);
  model.Upload(start);
  ASSERT_OK_AND_ASSIGN(SimplexSet after_upload, ExtractSet("m"));
  ASSERT_TRUE(after_upload == model.Expected());

  std::mt19937_64 rng(42 + d);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<v1::RefineRequest> requests;
  std::vector<SimplexSet> expected;
  for (int i = 0; i < 24; ++i) {
    std::vector<double> x(d);
    for (double& v : x) v = u(rng);
    const int level = 1 + static_cast<int>(rng() % N);
    if (i % 6 == 5) {
      std::vector<double> lo(d), hi(d);
      for (int k = 0; k < d; ++k) {
        lo[k] = std::min(x[k], 0.83) * 0.9 + 0.0123;
        hi[k] = lo[k] + 0.0977;
      }
      const int box_level = std::min(N, 3 + (i % 2));
      requests.push_back(BoxRequest("m", lo, hi, box_level, i + 1));
      model.RefineBox(lo, hi, box_level);
    } else {
      requests.push_back(PointRequest("m", x, level, i + 1));
      model.RefinePoint(x, level);
    }
    expected.push_back(model.Expected());
  }
  ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> responses, c().RefineAll(requests));
  CheckRun(requests, responses, after_upload, up.mesh().version(), expected);
  ASSERT_OK_AND_ASSIGN(client::ExtractedMesh final_mesh, Extract("m"));
  ExpectConforming(final_mesh.mesh);
  EXPECT_TRUE(SetOf(final_mesh.mesh) == expected.back());
  EXPECT_EQ(final_mesh.version, responses.back().version());
  ASSERT_OK_AND_ASSIGN(SimplexSet explicit_set, ExtractSet("m", v1::EXTRACT_SOURCE_EXPLICIT));
  EXPECT_TRUE(explicit_set == expected.back()) << "the explicit store differs";
  ASSERT_OK_AND_ASSIGN(v1::Mesh now, c().GetMesh("m"));
  EXPECT_EQ(now.version(), final_mesh.version);
  EXPECT_EQ(now.counts().cubes(), model.cubes().cubes.size());
  EXPECT_EQ(now.counts().simplices(), expected.back().size());
  EXPECT_EQ(now.counts().vertices(), final_mesh.mesh.num_vertices());
}

INSTANTIATE_TEST_SUITE_P(Dims, RefineCubesTest, ::testing::Values(2, 3, 4));

TEST_F(ServiceTest, RefineCubesByCubeCentre) {
  // For CUBES, refine_diamond takes a 0-diamond: a leaf's centre.
  const int d = 3, N = 4;
  ASSERT_OK_AND_ASSIGN(v1::Mesh m, Create("m", d, N, v1::MESH_KIND_CUBES));
  ASSERT_OK_AND_ASSIGN(SimplexSet s0, ExtractSet("m"));
  CubeModel model(d, N);
  // The root's centre on grid N + 1 is 2^N; then the centre of child 5.
  const uint32_t h = 1u << N;
  std::vector<v1::RefineRequest> requests = {
      DiamondRequest("m", d, Point{h, h, h}, false, 1),
      DiamondRequest("m", d, Point{h + h / 2, h / 2, h + h / 2}, false, 2)};
  std::vector<SimplexSet> expected;
  model.RefinePoint({0.5 + 1e-9, 0.5 + 1e-9, 0.5 + 1e-9}, 1);
  expected.push_back(model.Expected());
  model.RefinePoint({0.75, 0.25, 0.75}, 2);
  expected.push_back(model.Expected());
  ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> responses, c().RefineAll(requests));
  CheckRun(requests, responses, s0, m.version(), expected);
  ASSERT_OK_AND_ASSIGN(SimplexSet final_set, ExtractSet("m"));
  EXPECT_TRUE(final_set == expected.back());
}

class RefineDiamondsTest : public ServiceTest, public ::testing::WithParamInterface<int> {};

TEST_P(RefineDiamondsTest, ResponsesAndExtractMatchTheOfflineHierarchy) {
  const int d = GetParam();
  const int N = d == 2 ? 6 : d == 3 ? 4 : 3;
  ASSERT_OK_AND_ASSIGN(v1::Mesh m,
                       Create("m", d, N, v1::MESH_KIND_DIAMONDS, v1::STORAGE_FORM_BOTH));
  ASSERT_OK_AND_ASSIGN(DiamondHierarchy h, DiamondHierarchy::Create(d, N));
  ASSERT_OK_AND_ASSIGN(SimplexSet s0, ExtractSet("m"));
  ASSERT_TRUE(s0 == ExpectedDiamonds(h));
  std::mt19937_64 rng(7 + d);
  std::vector<v1::RefineRequest> requests;
  std::vector<SimplexSet> expected;
  for (int i = 0; i < 40; ++i) {
    const uint64_t id = i + 1;
    if (i % 4 == 3 && h.num_refined() > 1) {
      // Coarsen a refined diamond none of whose children is refined.
      std::vector<Point> refined = h.RefinedCentres();
      std::sort(refined.begin(), refined.end());
      std::shuffle(refined.begin(), refined.end(), rng);
      bool done = false;
      for (const Point& p : refined) {
        DiamondHierarchy copy = h;
        if (copy.Coarsen(p).ok()) {
          h = std::move(copy);
          requests.push_back(DiamondRequest("m", d, p, true, id));
          done = true;
          break;
        }
      }
      ASSERT_TRUE(done);
    } else {
      const Point p = RandomRefinableCentre(d, N, rng, i < 10 ? 1 : 0);
      ASSERT_OK(StatusOf(h.Refine(p)));
      requests.push_back(DiamondRequest("m", d, p, false, id));
    }
    expected.push_back(ExpectedDiamonds(h));
  }
  ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> responses, c().RefineAll(requests));
  CheckRun(requests, responses, s0, m.version(), expected);
  ASSERT_OK_AND_ASSIGN(client::ExtractedMesh final_mesh, Extract("m"));
  ExpectConforming(final_mesh.mesh);
  EXPECT_TRUE(SetOf(final_mesh.mesh) == expected.back());
  ASSERT_OK_AND_ASSIGN(SimplexSet explicit_set, ExtractSet("m", v1::EXTRACT_SOURCE_EXPLICIT));
  EXPECT_TRUE(explicit_set == expected.back()) << "the explicit store differs";
  ASSERT_OK_AND_ASSIGN(v1::Mesh now, c().GetMesh("m"));
  EXPECT_EQ(now.counts().refined_diamonds(), h.num_refined());
  EXPECT_EQ(now.counts().diamonds(), h.Encode().size());
  EXPECT_EQ(now.counts().simplices(), expected.back().size());
  EXPECT_EQ(now.counts().vertices(), final_mesh.mesh.num_vertices());
}

INSTANTIATE_TEST_SUITE_P(Dims, RefineDiamondsTest, ::testing::Values(2, 3, 4));

TEST_F(ServiceTest, RefineDiamondsByPointBoxAndErrorStaysConsistent) {
  // No offline model for these on diamonds: the responses must describe the
  // changes exactly, and every state must conform.
  const int d = 3, N = 5;
  ASSERT_OK_AND_ASSIGN(v1::Mesh m, Create("m", d, N, v1::MESH_KIND_DIAMONDS,
                                          v1::STORAGE_FORM_BOTH, "sphere"));
  ASSERT_OK_AND_ASSIGN(SimplexSet state, ExtractSet("m"));
  std::vector<v1::RefineRequest> requests = {
      PointRequest("m", {0.31, 0.42, 0.53}, 3, 1),
      PointRequest("m", {0.71, 0.12, 0.93}, 4, 2),
      BoxRequest("m", {0.13, 0.13, 0.13}, {0.41, 0.37, 0.29}, 4, 3)};
  v1::RefineRequest e;
  e.set_name("m");
  e.set_request_id(4);
  e.mutable_refine_to_error()->set_epsilon(0.05);
  requests.push_back(e);
  e.set_request_id(5);
  e.mutable_refine_to_error()->set_epsilon(0.01);
  e.mutable_refine_to_error()->set_relative(true);
  v1::Box* b = e.mutable_refine_to_error()->mutable_box();
  for (double v : {0.5, 0.5, 0.5}) b->add_lo(v);
  for (double v : {0.9, 0.9, 0.9}) b->add_hi(v);
  requests.push_back(e);
  ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> responses, c().RefineAll(requests));
  uint64_t version = m.version();
  for (size_t i = 0; i < responses.size(); ++i) {
    SCOPED_TRACE(requests[i].ShortDebugString());
    const v1::RefineResponse& r = responses[i];
    EXPECT_EQ(r.request_id(), requests[i].request_id());
    ASSERT_OK(RequestStatusToAbsl(r.status()));
    EXPECT_GT(WireCount(r.added()), 0u) << "these requests all refine something";
    EXPECT_EQ(r.version(), version + 1);
    version = r.version();
    ASSERT_OK(ApplyDelta(state, r));
    EXPECT_EQ(r.counts().simplices(), state.size());
    ExpectConforming(MeshOfSet(d, N, state));
  }
  ASSERT_OK_AND_ASSIGN(SimplexSet final_set, ExtractSet("m"));
  EXPECT_TRUE(final_set == state);
  ASSERT_OK_AND_ASSIGN(SimplexSet explicit_set, ExtractSet("m", v1::EXTRACT_SOURCE_EXPLICIT));
  EXPECT_TRUE(explicit_set == state);
  ExpectConforming(MeshOfSet(d, N, final_set));
}

TEST_F(ServiceTest, RefineErrorsAreAnsweredInTheStreamAndChangeNothing) {
  const int d = 3, N = 4;
  ASSERT_OK_AND_ASSIGN(v1::Mesh cm, Create("c", d, N, v1::MESH_KIND_CUBES, v1::STORAGE_FORM_BOTH));
  ASSERT_OK_AND_ASSIGN(v1::Mesh dm,
                       Create("d", d, N, v1::MESH_KIND_DIAMONDS, v1::STORAGE_FORM_BOTH));
  CubeModel cubes(d, N);
  ASSERT_OK_AND_ASSIGN(DiamondHierarchy h, DiamondHierarchy::Create(d, N));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const uint32_t side = 1u << N;
  struct Item {
    v1::RefineRequest request;
    absl::StatusCode code;  // kOk: a good request
  };
  std::vector<Item> items;
  auto add = [&](v1::RefineRequest r, absl::StatusCode code) {
    r.set_request_id(items.size() + 100);
    items.push_back({std::move(r), code});
  };
  using C = absl::StatusCode;
  for (const std::string name : {"c", "d"}) {
    const bool is_cubes = name == "c";
    const int grid = is_cubes ? N + 1 : N;
    add(PointRequest(name, {0.3, 0.3}, 2), C::kInvalidArgument);
    add(PointRequest(name, {0.3, 0.3, 0.3, 0.3}, 2), C::kInvalidArgument);
    add(PointRequest(name, {1.5, 0.3, 0.3}, 2), C::kInvalidArgument);
    add(PointRequest(name, {0.3, -0.1, 0.3}, 2), C::kInvalidArgument);
    add(PointRequest(name, {0.3, nan, 0.3}, 2), C::kInvalidArgument);
    add(PointRequest(name, {0.3, 0.3, 0.3}, -1), C::kInvalidArgument);
    add(PointRequest(name, {0.3, 0.3, 0.3}, is_cubes ? N + 1 : d * N + 1), C::kInvalidArgument);
    // A good one in between: the stream goes on.
    if (is_cubes) {
      add(PointRequest(name, {0.3, 0.3, 0.3}, 1), C::kOk);
      cubes.RefinePoint({0.3, 0.3, 0.3}, 1);
    } else {
      add(DiamondRequest(name, d, h.Root()), C::kOk);
      ASSERT_OK(StatusOf(h.Refine(h.Root())));
    }
    add(DiamondRequest(name, d, Point{0, 0, 0}), C::kInvalidArgument);  // a domain corner
    add(DiamondRequest(name, d, Point{(1u << grid) + 2, 2, 2}), C::kInvalidArgument);
    add(DiamondRequest(name, 2, Point{2, 2, 0}), C::kInvalidArgument);  // 2 coordinates
    // Not a cube centre (CUBES); an unrefined diamond (DIAMONDS).
    add(DiamondRequest(name, d, Point{1, 2, 2}, true),
        is_cubes ? C::kInvalidArgument : C::kFailedPrecondition);
    add(BoxRequest(name, {0.6, 0.1, 0.1}, {0.2, 0.5, 0.5}, 2), C::kInvalidArgument);  // lo > hi
    add(BoxRequest(name, {0.1, 0.1}, {0.2, 0.5}, 2), C::kInvalidArgument);
    add(BoxRequest(name, {0.1, 0.1, 0.1}, {0.2, 0.5, 1.5}, 2), C::kInvalidArgument);
    {
      v1::RefineRequest none;  // no operation
      none.set_name(name);
      add(none, C::kInvalidArgument);
      v1::RefineRequest e;  // no field
      e.set_name(name);
      e.mutable_refine_to_error()->set_epsilon(0.1);
      add(e, C::kFailedPrecondition);
    }
    if (is_cubes) {
      // Only 0-diamonds (cube centres) for CUBES: a face centre is not one.
      add(DiamondRequest(name, d, Point{side, side, 0}), C::kInvalidArgument);
      // Coarsening a leaf: it has no children to merge.
      add(DiamondRequest(name, d, Point{side / 2, side / 2, side / 2}, true),
          C::kFailedPrecondition);
    } else {
      // Finest scale and class (d - 1): no children.
      add(DiamondRequest(name, d, Point{1, 0, 0}), C::kInvalidArgument);
      // Coarsening a diamond whose children are refined.
      const Point p{side / 4, side / 4, side / 4};
      ASSERT_OK_AND_ASSIGN(std::vector<Point> chain, h.Refine(p));
      ASSERT_FALSE(chain.empty());
      add(DiamondRequest(name, d, p), C::kOk);
      add(DiamondRequest(name, d, h.Root(), true), C::kFailedPrecondition);
    }
    v1::RefineRequest other = PointRequest("no-such-mesh", {0.3, 0.3, 0.3}, 1);
    add(other, C::kNotFound);
    v1::RefineRequest noname = PointRequest("", {0.3, 0.3, 0.3}, 1);
    add(noname, C::kInvalidArgument);
  }
  std::vector<v1::RefineRequest> requests;
  for (const Item& it : items) requests.push_back(it.request);
  ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> responses, c().RefineAll(requests));
  ASSERT_EQ(responses.size(), items.size());
  uint64_t version_c = cm.version(), version_d = dm.version();
  for (size_t i = 0; i < items.size(); ++i) {
    SCOPED_TRACE(items[i].request.ShortDebugString());
    const v1::RefineResponse& r = responses[i];
    EXPECT_EQ(r.request_id(), items[i].request.request_id());
    const absl::Status st = RequestStatusToAbsl(r.status());
    EXPECT_EQ(st.code(), items[i].code) << st;
    uint64_t& v = items[i].request.name() == "c" ? version_c : version_d;
    if (items[i].code == C::kOk) {
      if (st.ok()) v = r.version();
    } else if (items[i].request.name() == "c" || items[i].request.name() == "d") {
      EXPECT_EQ(r.version(), v) << "a failed request reports the unchanged version";
      EXPECT_EQ(WireCount(r.removed()) + WireCount(r.added()), 0u);
    }
  }
  // Only the good requests took effect.
  ASSERT_OK_AND_ASSIGN(SimplexSet cs, ExtractSet("c"));
  EXPECT_TRUE(cs == cubes.Expected());
  ASSERT_OK_AND_ASSIGN(SimplexSet ds, ExtractSet("d"));
  EXPECT_TRUE(ds == ExpectedDiamonds(h));
  ASSERT_OK_AND_ASSIGN(v1::Mesh c_now, c().GetMesh("c"));
  ASSERT_OK_AND_ASSIGN(v1::Mesh d_now, c().GetMesh("d"));
  EXPECT_EQ(c_now.version(), version_c);
  EXPECT_EQ(d_now.version(), version_d);
  ASSERT_OK_AND_ASSIGN(SimplexSet ce, ExtractSet("c", v1::EXTRACT_SOURCE_EXPLICIT));
  EXPECT_TRUE(ce == cs);
  ASSERT_OK_AND_ASSIGN(SimplexSet de, ExtractSet("d", v1::EXTRACT_SOURCE_EXPLICIT));
  EXPECT_TRUE(de == ds);
}

// refine_box is refused from its lower bound, before any split: the level-L
// cells meeting the box times d! (CUBES), vol(box) 2^(dL) d! (DIAMONDS).
// For the whole domain both equal the uniform level-L mesh exactly, so one
// simplex less than that is refused naming the estimate, and the limit
// itself is granted and makes exactly that many.
TEST_F(ServiceTest, RefineBoxOverTheLimitIsRefusedFromItsLowerBound) {
  const int d = 3, N = 7, L = 4;
  const uint64_t uniform = 6 * (uint64_t{1} << (d * L));  // 24576
  StartServer({absl::StrCat("--max_cells=", uniform - 1)});
  for (v1::MeshKind kind : {v1::MESH_KIND_CUBES, v1::MESH_KIND_DIAMONDS}) {
    const std::string name = kind == v1::MESH_KIND_CUBES ? "c" : "d";
    ASSERT_OK(StatusOf(Create(name, d, N, kind, v1::STORAGE_FORM_BOTH)));
  }
  // A point refinement first, so that the meshes are not the initial ones.
  ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> small,
                       c().RefineAll({PointRequest("c", {0.3, 0.3, 0.3}, 2, 1),
                                      PointRequest("d", {0.3, 0.3, 0.3}, 2, 2)}));
  for (const auto& r : small) ASSERT_OK(RequestStatusToAbsl(r.status()));
  for (const std::string name : {"c", "d"}) {
    SCOPED_TRACE(name);
    ASSERT_OK_AND_ASSIGN(Snapshot before, Take(name));
    ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> big,
                         c().RefineAll({BoxRequest(name, {0, 0, 0}, {1, 1, 1}, L, 3)}));
    const absl::Status st = RequestStatusToAbsl(big[0].status());
    EXPECT_CODE(st, kResourceExhausted);
    EXPECT_THAT(std::string(st.message()),
                HasSubstr(absl::StrCat("refine_box to level ", L, " would make at least ", uniform,
                                       " simplices, over the server's limit of ", uniform - 1)));
    EXPECT_EQ(big[0].version(), before.mesh.version());
    ExpectUnchanged(before, "refine_box over --max_cells");
  }
  // A box of one level-L cell's half-width around a cell corner meets 2^d
  // cells: CUBES refuses 8 d! = 48 simplices or more against a limit of 47,
  // however small the box's volume.
  StartServer({"--max-cells=47"});  // the hyphen form; the others use the underscore alias
  ASSERT_OK(StatusOf(Create("tiny", d, N, v1::MESH_KIND_CUBES)));
  ASSERT_OK_AND_ASSIGN(Snapshot tiny, Take("tiny"));
  ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> corner,
                       c().RefineAll({BoxRequest("tiny", {0.49, 0.49, 0.49}, {0.51, 0.51, 0.51}, 1, 4)}));
  const absl::Status corner_st = RequestStatusToAbsl(corner[0].status());
  EXPECT_CODE(corner_st, kResourceExhausted);
  EXPECT_THAT(std::string(corner_st.message()), HasSubstr("refine_box to level 1 would make at least 48 simplices, over the server's limit of 47"));
  ExpectUnchanged(tiny, "refine_box meeting 8 cells over a limit of 47");

  // At the limit: granted, exactly the uniform mesh.
  StartServer({absl::StrCat("--max_cells=", uniform)});
  for (const std::string name : {"c", "d"}) {
    SCOPED_TRACE(name);
    ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> ok,
                         c().RefineAll({BoxRequest(name, {0, 0, 0}, {1, 1, 1}, L, 5)}));
    ASSERT_OK(RequestStatusToAbsl(ok[0].status()));
    EXPECT_EQ(ok[0].counts().simplices(), uniform);
    ASSERT_OK_AND_ASSIGN(SimplexSet now, ExtractSet(name));
    EXPECT_EQ(now.size(), uniform);
  }
}

// Refused at once: a refine_box whose lower bound (6 * 2^36 simplices) is
// far over the default limit returns without building anything (the
// running count alone would first build 50M simplices: minutes).
TEST_F(ServiceTest, RefineBoxFarOverTheLimitIsRefusedQuickly) {
  const int d = 3, N = 12;
  for (v1::MeshKind kind : {v1::MESH_KIND_CUBES, v1::MESH_KIND_DIAMONDS}) {
    const std::string name = kind == v1::MESH_KIND_CUBES ? "c" : "d";
    SCOPED_TRACE(name);
    ASSERT_OK(StatusOf(Create(name, d, N, kind)));
    ASSERT_OK_AND_ASSIGN(Snapshot before, Take(name));
    const int level = kind == v1::MESH_KIND_CUBES ? N : N - 1;
    const auto start = std::chrono::steady_clock::now();
    ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> r,
                         c().RefineAll({BoxRequest(name, {0, 0, 0}, {1, 1, 1}, level, 1)}));
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const absl::Status st = RequestStatusToAbsl(r[0].status());
    EXPECT_CODE(st, kResourceExhausted);
    EXPECT_THAT(std::string(st.message()),
                HasSubstr(absl::StrCat("would make at least ", 6 * (uint64_t{1} << (d * level)),
                                       " simplices, over the server's limit of ")));
    // The default limit follows this machine's memory.
    EXPECT_THAT(std::string(st.message()), HasSubstr("(--max-cells)"));
    EXPECT_LT(seconds, 5.0);
    ExpectUnchanged(before, "refine_box far over the limit");
  }
}

// UploadCubes checks, each before the step it guards: the cubes received
// times d!, then the balanced cubes times d! (counted by the balancer
// before it builds them), then the exact ClosedFormSimplexCount before triangulating. Each
// refusal names its estimate and the limit and changes nothing; the exact
// count as the limit is granted.
TEST_F(ServiceTest, UploadCubesOverTheLimitIsRefusedBeforeEachStep) {
  const int d = 3, N = 6;
  ASSERT_OK_AND_ASSIGN(CubeMesh cubes, GenerateCubeMesh(d, GeneratorKind::kPoint, 5, 5));
  const CubeMesh balanced = Balance(cubes, Connectivity::kEdge);
  const uint64_t K = cubes.cubes.size(), B = balanced.cubes.size();
  const uint64_t S = static_cast<uint64_t>(ClosedFormSimplexCount(balanced));
  const uint64_t upper = SimplexCountBound(d, B);
  // The premises: each limit below is past the checks before it.
  ASSERT_LT(6 * K, 6 * B);
  ASSERT_LT(6 * B, S);
  ASSERT_GT(upper, S);
  struct Case {
    uint64_t limit;
    std::string says;
  };
  const std::vector<Case> cases = {
      {6 * K - 1, absl::StrCat("the upload's ", K, " cubes so far (d! = 6 simplices or more each) "
                               "would make at least ", 6 * K, " simplices, over the server's limit of ",
                               6 * K - 1)},
      // The balancer stops once its count is over: a count it has reached.
      {6 * B - 1, "the edge-balanced mesh of at least "},
      {S - 1, absl::StrCat("triangulating the edge-balanced mesh of ", B, " cubes would make ", S,
                           " simplices, over the server's limit of ", S - 1)},
  };
  bool created = false;
  for (const Case& cs : cases) {
    SCOPED_TRACE(cs.limit);
    StartServer({absl::StrCat("--max_cells=", cs.limit)});
    if (!created) {
      ASSERT_OK(StatusOf(Create("m", d, N, v1::MESH_KIND_CUBES, v1::STORAGE_FORM_BOTH)));
      created = true;
    }
    ASSERT_OK_AND_ASSIGN(Snapshot before, Take("m"));
    const absl::Status st = StatusOf(c().UploadCubes("m", cubes));
    EXPECT_CODE(st, kResourceExhausted);
    EXPECT_THAT(std::string(st.message()), HasSubstr(cs.says));
    EXPECT_THAT(std::string(st.message()),
                HasSubstr(absl::StrCat("over the server's limit of ", cs.limit)));
    ExpectUnchanged(before, cs.says);
  }
  StartServer({absl::StrCat("--max_cells=", S)});
  ASSERT_OK_AND_ASSIGN(v1::UploadCubesResponse up, c().UploadCubes("m", cubes));
  EXPECT_EQ(up.mesh().counts().cubes(), B);
  EXPECT_EQ(up.mesh().counts().simplices(), S);
  ASSERT_OK_AND_ASSIGN(SimplexSet now, ExtractSet("m"));
  EXPECT_EQ(now.size(), S);
}

// CreateMesh: the initial mesh has d! simplices; over the limit it is
// refused naming both, and nothing is stored.
TEST_F(ServiceTest, CreateMeshOverTheLimitIsRefused) {
  StartServer({"--max_cells=100"});
  ASSERT_OK(StatusOf(Create("four", 4, 3, v1::MESH_KIND_CUBES)));  // 24 simplices
  for (v1::MeshKind kind : {v1::MESH_KIND_CUBES, v1::MESH_KIND_DIAMONDS}) {
    const absl::StatusOr<v1::Mesh> five = Create("five", 5, 3, kind);
    EXPECT_CODE(five, kResourceExhausted);
    EXPECT_THAT(std::string(five.status().message()),
                HasSubstr("a new mesh of dimension 5 (the root " +
                          std::string(kind == v1::MESH_KIND_CUBES ? "cube" : "diamond") +
                          ") would make 120 simplices, over the server's limit of 100"));
    EXPECT_CODE(c().GetMesh("five"), kNotFound);
  }
  ASSERT_OK_AND_ASSIGN(std::vector<v1::Mesh> all, c().ListMeshes());
  ASSERT_EQ(all.size(), 1u);
  EXPECT_EQ(all[0].name(), "four");
}

TEST_F(ServiceTest, RefineBeyondMaxCellsIsResourceExhaustedAndChangesNothing) {
  StartServer({"--max_cells=5000"});
  const int d = 3, N = 7;
  ASSERT_OK_AND_ASSIGN(v1::Mesh cm, Create("c", d, N, v1::MESH_KIND_CUBES, v1::STORAGE_FORM_BOTH));
  ASSERT_OK_AND_ASSIGN(v1::Mesh dm,
                       Create("d", d, N, v1::MESH_KIND_DIAMONDS, v1::STORAGE_FORM_BOTH));
  ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> small,
                       c().RefineAll({PointRequest("c", {0.3, 0.3, 0.3}, 2, 1),
                                      PointRequest("d", {0.3, 0.3, 0.3}, 3, 2)}));
  for (const auto& r : small) ASSERT_OK(RequestStatusToAbsl(r.status()));
  ASSERT_OK_AND_ASSIGN(Snapshot cb, Take("c"));
  ASSERT_OK_AND_ASSIGN(Snapshot db, Take("d"));
  ASSERT_OK_AND_ASSIGN(
      std::vector<v1::RefineResponse> big,
      c().RefineAll({BoxRequest("c", {0, 0, 0}, {1, 1, 1}, N, 3),
                     BoxRequest("d", {0, 0, 0}, {1, 1, 1}, N - 1, 4),
                     PointRequest("c", {0.7, 0.7, 0.7}, 2, 5)}));
  EXPECT_CODE(RequestStatusToAbsl(big[0].status()), kResourceExhausted);
  EXPECT_CODE(RequestStatusToAbsl(big[1].status()), kResourceExhausted);
  EXPECT_EQ(big[0].version(), cb.mesh.version());
  EXPECT_EQ(big[1].version(), db.mesh.version());
  ExpectUnchanged(db, "a refinement beyond --max_cells");
  // The stream went on: the small request after them worked.
  ASSERT_OK(RequestStatusToAbsl(big[2].status()));
  CubeModel model(d, N);
  model.RefinePoint({0.3, 0.3, 0.3}, 2);
  model.RefinePoint({0.7, 0.7, 0.7}, 2);
  ASSERT_OK_AND_ASSIGN(SimplexSet cs, ExtractSet("c"));
  EXPECT_TRUE(cs == model.Expected());
}

// ------------------------------------------------------------ deadlines

TEST_F(ServiceTest, DeadlinesAreHonoured) {
  const int d = 3, N = 7;
  ASSERT_OK_AND_ASSIGN(v1::Mesh m, Create("big", d, N, v1::MESH_KIND_CUBES));
  ASSERT_OK_AND_ASSIGN(CubeMesh uniform, GenerateCubeMesh(d, GeneratorKind::kUniform, 5));
  ASSERT_OK(StatusOf(c().UploadCubes("big", uniform)));  // 32768 cubes, 196608 simplices
  ASSERT_OK_AND_ASSIGN(Snapshot before, Take("big"));
  const MeshClient hurried = c().WithDeadline(std::chrono::milliseconds(5));
  v1::ExtractRequest er;
  er.set_name("big");
  er.set_chunk_simplices(64);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_CODE(hurried.ExtractToMesh(er), kDeadlineExceeded);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(3));
  // A big refinement (to 262144 cubes) on a stream with a tiny deadline:
  // DEADLINE_EXCEEDED, and the refinement is committed wholly or not at all.
  const std::vector<double> lo = {0.01, 0.01, 0.01}, hi = {0.99, 0.99, 0.99};
  const MeshClient hurried_refine = c().WithDeadline(std::chrono::milliseconds(20));
  EXPECT_CODE(hurried_refine.RefineAll({BoxRequest("big", lo, hi, 6, 1)}), kDeadlineExceeded);
  // A small request after it: a mesh's writes are serialized, so it is
  // answered after the big one is done (or dropped).
  const std::vector<double> x = {0.123, 0.456, 0.789};
  ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> small,
                       c().RefineAll({PointRequest("big", x, N, 2)}));
  ASSERT_OK(RequestStatusToAbsl(small[0].status()));
  ASSERT_OK_AND_ASSIGN(SimplexSet now, ExtractSet("big"));
  CubeModel model(d, N);
  model.Upload(uniform);
  if (small[0].version() == before.mesh.version() + 1) {
    model.RefinePoint(x, N);
    EXPECT_TRUE(now == model.Expected()) << "the small request alone";
  } else {
    EXPECT_EQ(small[0].version(), before.mesh.version() + 2);
    model.RefineBox(lo, hi, 6);
    model.RefinePoint(x, N);
    EXPECT_TRUE(now == model.Expected()) << "a partial refinement was committed";
  }
}

// ------------------------------------------------------------- extract

// The records of a mesh whose centre lies in the closed box, decoded.
SimplexSet RecordsInBox(const DiamondRecords& records, const std::vector<double>& lo,
                        const std::vector<double>& hi) {
  const int d = records.dim;
  std::vector<uint64_t> expanded;
  const double scale = std::ldexp(1.0, -records.grid);
  for (size_t r = 0; r < records.size(); ++r) {
    const Point c = CentreOfKey(d, records.keys[r]);
    bool in = true;
    for (int k = 0; k < d && in; ++k) in = c[k] * scale >= lo[k] && c[k] * scale <= hi[k];
    if (in) DecodeRecords(records, r, r + 1, expanded);
  }
  SimplexSet out;
  for (size_t i = 0; i + d + 1 <= expanded.size(); i += d + 1) {
    SimplexKey k{};
    std::copy(expanded.begin() + i, expanded.begin() + i + d + 1, k.begin());
    SortPrefix(k, d + 1);
    out.push_back(k);
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST_F(ServiceTest, ExtractBoxGivesTheDiamondsCentredInTheBox) {
  const int d = 3, N = 4;
  ASSERT_OK_AND_ASSIGN(v1::Mesh dm,
                       Create("d", d, N, v1::MESH_KIND_DIAMONDS, v1::STORAGE_FORM_BOTH));
  ASSERT_OK_AND_ASSIGN(DiamondHierarchy h, DiamondHierarchy::Create(d, N));
  std::mt19937_64 rng(3);
  std::vector<v1::RefineRequest> reqs;
  for (int i = 0; i < 30; ++i) {
    const Point p = RandomRefinableCentre(d, N, rng);
    ASSERT_OK(StatusOf(h.Refine(p)));
    reqs.push_back(DiamondRequest("d", d, p, false, i + 1));
  }
  ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> rr, c().RefineAll(reqs));
  for (const auto& r : rr) ASSERT_OK(RequestStatusToAbsl(r.status()));

  ASSERT_OK_AND_ASSIGN(v1::Mesh cm, Create("c", d, N, v1::MESH_KIND_CUBES, v1::STORAGE_FORM_BOTH));
  ASSERT_OK_AND_ASSIGN(CubeMesh cubes, GenerateCubeMesh(d, GeneratorKind::kPoint, N, 9));
  ASSERT_OK(StatusOf(c().UploadCubes("c", cubes)));
  CubeModel model(d, N);
  model.Upload(cubes);
  TriangulateOptions o;
  o.grid = N + 1;
  ASSERT_OK_AND_ASSIGN(SimplexMesh tri, Triangulate(model.cubes(), o));
  ASSERT_OK_AND_ASSIGN(DiamondRecords cube_records, EncodeSimplices(tri));

  const std::vector<std::pair<std::vector<double>, std::vector<double>>> boxes = {
      {{0.1, 0.1, 0.1}, {0.45, 0.61, 0.3}},
      {{0.0, 0.0, 0.0}, {1.0, 1.0, 1.0}},
      {{0.51, 0.03, 0.2}, {0.97, 0.49, 0.8}},
      {{0.3, 0.3, 0.3}, {0.3, 0.3, 0.3}}};
  for (const auto& [lo, hi] : boxes) {
    SCOPED_TRACE(absl::StrCat(lo[0], ",", lo[1], ",", lo[2], " .. ", hi[0], ",", hi[1], ",", hi[2]));
    v1::Box box;
    for (double v : lo) box.add_lo(v);
    for (double v : hi) box.add_hi(v);
    for (const auto& [name, records] :
         {std::pair<std::string, DiamondRecords>{"d", h.Encode()}, {"c", cube_records}}) {
      SCOPED_TRACE(name);
      const SimplexSet want = RecordsInBox(records, lo, hi);
      for (v1::ExtractSource src : {v1::EXTRACT_SOURCE_DIAMOND, v1::EXTRACT_SOURCE_EXPLICIT}) {
        SCOPED_TRACE(v1::ExtractSource_Name(src));
        ASSERT_OK_AND_ASSIGN(client::ExtractedMesh got, Extract(name, src, 0, &box, 10));
        EXPECT_OK(CheckOrientation(got.mesh));
        const SimplexSet s = SetOf(got.mesh);
        EXPECT_FALSE(HasDuplicates(s));
        EXPECT_TRUE(s == want) << s.size() << " simplices served, " << want.size() << " offline";
        const SimplexSet all = name == "d" ? ExpectedDiamonds(h) : model.Expected();
        EXPECT_TRUE(std::includes(all.begin(), all.end(), s.begin(), s.end()));
      }
    }
  }
  // A box of the wrong dimension or upside down.
  v1::Box bad;
  for (double v : {0.1, 0.1}) bad.add_lo(v);
  for (double v : {0.5, 0.5}) bad.add_hi(v);
  EXPECT_CODE(Extract("d", v1::EXTRACT_SOURCE_DIAMOND, 0, &bad), kInvalidArgument);
  v1::Box flipped;
  for (double v : {0.5, 0.5, 0.5}) flipped.add_lo(v);
  for (double v : {0.1, 0.1, 0.1}) flipped.add_hi(v);
  EXPECT_CODE(Extract("d", v1::EXTRACT_SOURCE_DIAMOND, 0, &flipped), kInvalidArgument);
}

TEST_F(ServiceTest, ExtractExplicitEqualsDiamondForBothStorage) {
  const int d = 3, N = 5;
  ASSERT_OK_AND_ASSIGN(v1::Mesh cm, Create("c", d, N, v1::MESH_KIND_CUBES, v1::STORAGE_FORM_BOTH));
  ASSERT_OK_AND_ASSIGN(CubeMesh cubes, GenerateCubeMesh(d, GeneratorKind::kSphere, 4, 1));
  ASSERT_OK(StatusOf(c().UploadCubes("c", cubes)));
  ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> rr,
                       c().RefineAll({PointRequest("c", {0.12, 0.34, 0.56}, N, 1)}));
  ASSERT_OK(RequestStatusToAbsl(rr[0].status()));
  ASSERT_OK_AND_ASSIGN(v1::Mesh dm, Create("d", d, N, v1::MESH_KIND_DIAMONDS,
                                           v1::STORAGE_FORM_BOTH, "torus"));
  v1::RefineRequest e;
  e.set_name("d");
  e.set_request_id(1);
  e.mutable_refine_to_error()->set_epsilon(0.02);
  ASSERT_OK_AND_ASSIGN(rr, c().RefineAll({e}));
  ASSERT_OK(RequestStatusToAbsl(rr[0].status()));
  for (const std::string name : {"c", "d"}) {
    SCOPED_TRACE(name);
    ASSERT_OK_AND_ASSIGN(client::ExtractedMesh a, Extract(name, v1::EXTRACT_SOURCE_DIAMOND));
    ASSERT_OK_AND_ASSIGN(client::ExtractedMesh b, Extract(name, v1::EXTRACT_SOURCE_EXPLICIT));
    EXPECT_EQ(a.version, b.version);
    ExpectConforming(a.mesh);
    EXPECT_GT(a.mesh.num_simplices(), 100u);
    EXPECT_TRUE(SetOf(a.mesh) == SetOf(b.mesh));
  }
  // An EXPLICIT-only mesh serves from its explicit store.
  ASSERT_OK_AND_ASSIGN(v1::Mesh em,
                       Create("e", d, N, v1::MESH_KIND_CUBES, v1::STORAGE_FORM_EXPLICIT));
  ASSERT_OK(StatusOf(c().UploadCubes("e", cubes)));
  CubeModel model(d, N);
  model.Upload(cubes);
  ASSERT_OK_AND_ASSIGN(SimplexSet es, ExtractSet("e", v1::EXTRACT_SOURCE_EXPLICIT));
  EXPECT_TRUE(es == model.Expected());
}

TEST_F(ServiceTest, ExtractChunksAndValues) {
  const int d = 3, N = 4;
  ASSERT_OK_AND_ASSIGN(v1::Mesh m, Create("m", d, N, v1::MESH_KIND_DIAMONDS,
                                          v1::STORAGE_FORM_BOTH, "sphere"));
  v1::RefineRequest e;
  e.set_name("m");
  e.set_request_id(1);
  e.mutable_refine_to_error()->set_epsilon(0.01);
  ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> rr, c().RefineAll({e}));
  ASSERT_OK(RequestStatusToAbsl(rr[0].status()));
  ASSERT_OK_AND_ASSIGN(client::ExtractedMesh whole, Extract("m"));
  ASSERT_GT(whole.mesh.num_simplices(), 50u);
  for (uint32_t chunk : {1u, 5u, 1000u}) {
    SCOPED_TRACE(chunk);
    for (v1::ExtractSource src : {v1::EXTRACT_SOURCE_DIAMOND, v1::EXTRACT_SOURCE_EXPLICIT}) {
      ASSERT_OK_AND_ASSIGN(client::ExtractedMesh got, Extract("m", src, 0, nullptr, chunk, false,
                                                              0, v1::VERTEX_ENCODING_PACKED));
      EXPECT_LE(got.max_chunk_simplices, chunk);
      EXPECT_GE(got.chunks, (whole.mesh.num_simplices() + chunk - 1) / chunk);
      EXPECT_TRUE(SetOf(got.mesh) == SetOf(whole.mesh));
    }
    // Records: whole ones, standing for at most chunk simplices, or one
    // record when a single one has more.
    ASSERT_OK_AND_ASSIGN(client::ExtractedMesh got,
                         Extract("m", v1::EXTRACT_SOURCE_DIAMOND, 0, nullptr, chunk, false, 0,
                                 v1::VERTEX_ENCODING_DIAMONDS));
    EXPECT_LE(got.max_chunk_simplices, std::max<uint64_t>(chunk, MaxSimplicesPerRecord(d)));
    EXPECT_TRUE(SetOf(got.mesh) == SetOf(whole.mesh));
  }
  // Values: the synthetic field sampled on the vertex grid.
  ASSERT_OK_AND_ASSIGN(ScalarField f, SampleSynthetic(SyntheticKind::kSphere, d, N));
  for (v1::ExtractSource src : {v1::EXTRACT_SOURCE_DIAMOND, v1::EXTRACT_SOURCE_EXPLICIT}) {
    SCOPED_TRACE(v1::ExtractSource_Name(src));
    ASSERT_OK_AND_ASSIGN(client::ExtractedMesh got, Extract("m", src, 0, nullptr, 7, true));
    ASSERT_EQ(got.vertex_values.size(), got.mesh.num_vertices());
    int wrong = 0;
    for (size_t v = 0; v < got.mesh.num_vertices(); ++v) {
      const float want = f.at(got.mesh.vertex(v));
      if (std::abs(got.vertex_values[v] - want) > 1e-6f * (1 + std::abs(want)) && ++wrong <= 5) {
        ADD_FAILURE() << "vertex " << v << ": " << got.vertex_values[v] << " != " << want;
      }
    }
    EXPECT_EQ(wrong, 0);
  }
  // Without with_values, no values.
  ASSERT_OK_AND_ASSIGN(client::ExtractedMesh plain, Extract("m"));
  EXPECT_TRUE(plain.vertex_values.empty());
}

TEST_F(ServiceTest, ExtractNamesVersions) {
  const int d = 3, N = 4;
  ASSERT_OK_AND_ASSIGN(v1::Mesh m, Create("m", d, N, v1::MESH_KIND_DIAMONDS));
  ASSERT_OK_AND_ASSIGN(DiamondHierarchy h, DiamondHierarchy::Create(d, N));
  std::mt19937_64 rng(5);
  std::vector<SimplexSet> states = {ExpectedDiamonds(h)};  // states[v - 1]
  std::vector<v1::RefineRequest> reqs;
  for (int i = 0; i < 120; ++i) {
    Point p;
    do {
      p = RandomRefinableCentre(d, N, rng);
    } while (h.IsRefined(p));
    ASSERT_OK(StatusOf(h.Refine(p)));
    states.push_back(ExpectedDiamonds(h));
    reqs.push_back(DiamondRequest("m", d, p, false, i + 1));
  }
  ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> rr, c().RefineAll(reqs));
  for (const auto& r : rr) ASSERT_OK(RequestStatusToAbsl(r.status()));
  ASSERT_OK_AND_ASSIGN(v1::Mesh now, c().GetMesh("m"));
  ASSERT_EQ(now.version(), states.size());
  const uint64_t v = now.version();
  ASSERT_OK_AND_ASSIGN(SimplexSet cur, ExtractSet("m", v1::EXTRACT_SOURCE_DIAMOND, v));
  EXPECT_TRUE(cur == states[v - 1]);
  ASSERT_OK_AND_ASSIGN(client::ExtractedMesh prev, Extract("m", v1::EXTRACT_SOURCE_DIAMOND, v - 1));
  EXPECT_EQ(prev.version, v - 1);
  EXPECT_TRUE(SetOf(prev.mesh) == states[v - 2]) << "version " << v - 1;
  // Version 1 is 120 changes old: the server either still holds it exactly
  // or says OUT_OF_RANGE.
  absl::StatusOr<client::ExtractedMesh> old = Extract("m", v1::EXTRACT_SOURCE_DIAMOND, 1);
  if (old.ok()) {
    EXPECT_TRUE(SetOf(old->mesh) == states[0]) << "version 1 served wrong";
  } else {
    EXPECT_CODE(old, kOutOfRange);
  }
  // A version that does not exist yet.
  absl::StatusOr<client::ExtractedMesh> future = Extract("m", v1::EXTRACT_SOURCE_DIAMOND, v + 5);
  EXPECT_FALSE(future.ok()) << "version " << v + 5 << " was served";
}

// Every extraction is positively oriented: both kinds, both sources, both
// vertex encodings, d = 2..6, after refinements that reach every class.
TEST_F(ServiceTest, EveryExtractionIsPositivelyOriented) {
  for (int d = 2; d <= 6; ++d) {
    const int N = d == 2 ? 6 : (d == 3 ? 4 : 2);
    for (v1::MeshKind kind : {v1::MESH_KIND_CUBES, v1::MESH_KIND_DIAMONDS}) {
      const std::string name = absl::StrCat("o", d, v1::MeshKind_Name(kind));
      SCOPED_TRACE(name);
      ASSERT_OK_AND_ASSIGN(v1::Mesh m, Create(name, d, N, kind, v1::STORAGE_FORM_BOTH, "sphere"));
      std::vector<double> x(d, 0.3);
      std::vector<double> y(d, 0.8);
      // A DIAMONDS mesh of grid N refines points down to level N - 1.
      const int level = kind == v1::MESH_KIND_CUBES ? N : N - 1;
      ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> rr,
                           c().RefineAll({PointRequest(name, x, level, 1),
                                          PointRequest(name, y, level - 1, 2)}));
      for (const v1::RefineResponse& r : rr) {
        ASSERT_OK(RequestStatusToAbsl(r.status()));
        for (const v1::Simplices* w : {&r.added(), &r.removed()}) {
          EXPECT_OK(CheckOrientation(WireMesh(*w, 31)));
        }
      }
      for (v1::ExtractSource src : {v1::EXTRACT_SOURCE_DIAMOND, v1::EXTRACT_SOURCE_EXPLICIT}) {
        for (v1::VertexEncoding enc : {v1::VERTEX_ENCODING_COORDS, v1::VERTEX_ENCODING_PACKED}) {
          SCOPED_TRACE(absl::StrCat(v1::ExtractSource_Name(src), " ",
                                    v1::VertexEncoding_Name(enc)));
          v1::ExtractRequest r;
          r.set_name(name);
          r.set_source(src);
          r.set_vertex_encoding(enc);
          ASSERT_OK_AND_ASSIGN(client::ExtractedMesh got, c().ExtractToMesh(r));
          ASSERT_GT(got.mesh.num_simplices(), 0u);
          ExpectConforming(got.mesh);
        }
      }
    }
  }
}

// From the diamond store, as records (the default) or as vertices (packed,
// coords, with values), the mesh carries each simplex's level and diamond
// class. The encoder accepts the classes (it refuses a wrong class label),
// and both match the offline triangulation's. The explicit store has none.
TEST_F(ServiceTest, ExtractedMeshCarriesLevelsAndDiamondClasses) {
  const int d = 3, N = 6;
  ASSERT_OK_AND_ASSIGN(CubeMesh cubes, GenerateCubeMesh(d, GeneratorKind::kRandom, 4, 3));
  ASSERT_OK(StatusOf(Create("c", d, N, v1::MESH_KIND_CUBES, v1::STORAGE_FORM_BOTH, "sphere")));
  ASSERT_OK(StatusOf(c().UploadCubes("c", cubes)));
  ASSERT_OK(StatusOf(Create("h", d, N, v1::MESH_KIND_DIAMONDS, v1::STORAGE_FORM_BOTH, "sphere")));
  ASSERT_OK(StatusOf(c().RefineAll({PointRequest("h", {0.3, 0.3, 0.3}, 5, 1)})));
  // Per simplex (its sorted corners on the finest grid): (level, class).
  auto labels_of = [](const SimplexMesh& m, int grid_shift) {
    std::map<std::vector<uint64_t>, std::pair<int, int>> out;
    for (size_t t = 0; t < m.num_simplices(); ++t) {
      std::vector<uint64_t> key;
      for (int v = 0; v <= m.dim; ++v) {
        Point p = m.vertex(m.simplex(t)[v]);
        for (int k = 0; k < m.dim; ++k) p[k] <<= grid_shift;
        key.push_back(PackPoint(m.dim, p));
      }
      std::sort(key.begin(), key.end());
      out[key] = {m.level[t], m.diamond_class[t]};
    }
    return out;
  };
  for (const std::string name : {"c", "h"}) {
    SCOPED_TRACE(name);
    ASSERT_OK_AND_ASSIGN(client::ExtractedMesh got, Extract(name));
    ASSERT_EQ(got.mesh.diamond_class.size(), got.mesh.num_simplices());
    ASSERT_EQ(got.mesh.level.size(), got.mesh.num_simplices());
    EXPECT_OK(EncodeSimplices(got.mesh).status());
    const auto want = labels_of(got.mesh, 0);
    for (v1::VertexEncoding enc : {v1::VERTEX_ENCODING_PACKED, v1::VERTEX_ENCODING_COORDS}) {
      for (bool values : {false, true}) {
        SCOPED_TRACE(absl::StrCat(v1::VertexEncoding_Name(enc), values ? " with values" : ""));
        ASSERT_OK_AND_ASSIGN(client::ExtractedMesh vertices,
                             Extract(name, v1::EXTRACT_SOURCE_DIAMOND, 0, nullptr, 0, values, 0,
                                     enc));
        ASSERT_EQ(vertices.mesh.level.size(), vertices.mesh.num_simplices());
        EXPECT_TRUE(labels_of(vertices.mesh, 0) == want);
        EXPECT_EQ(vertices.vertex_values.empty(), !values);
      }
    }
    ASSERT_OK_AND_ASSIGN(client::ExtractedMesh explicit_store,
                         Extract(name, v1::EXTRACT_SOURCE_EXPLICIT, 0, nullptr, 0, false, 0,
                                 v1::VERTEX_ENCODING_PACKED));
    EXPECT_TRUE(explicit_store.mesh.level.empty());
    EXPECT_TRUE(explicit_store.mesh.diamond_class.empty());
  }
  // The CUBES mesh's labels are the offline triangulation's.
  ASSERT_OK_AND_ASSIGN(client::ExtractedMesh got, Extract("c"));
  ASSERT_OK_AND_ASSIGN(SimplexMesh offline, Triangulate(Balance(cubes, Connectivity::kEdge)));
  ASSERT_GE(got.mesh.grid, offline.grid);
  const auto offline_labels = labels_of(offline, got.mesh.grid - offline.grid);
  EXPECT_TRUE(labels_of(got.mesh, 0) == offline_labels);
  std::set<int> levels;
  for (const auto& [key, label] : offline_labels) levels.insert(label.first);
  EXPECT_GT(levels.size(), 1u) << "one level only: a wrong scale would not show";
}

// MeshAssembler, fed the serialized messages of an Extract answer that the
// caller ran itself, gives what ExtractToMesh gives, in every encoding; a
// message that is no ExtractResponse is refused, and so is all after it.
TEST_F(ServiceTest, MeshAssemblerMatchesExtractToMesh) {
  ASSERT_OK(StatusOf(Create("h", 3, 5, v1::MESH_KIND_DIAMONDS, v1::STORAGE_FORM_BOTH, "sphere")));
  ASSERT_OK(StatusOf(c().RefineAll({PointRequest("h", {0.3, 0.3, 0.3}, 4, 1)})));
  for (v1::VertexEncoding enc : {v1::VERTEX_ENCODING_UNSPECIFIED, v1::VERTEX_ENCODING_PACKED,
                                 v1::VERTEX_ENCODING_COORDS}) {
    for (bool values : {false, true}) {
      if (values && enc == v1::VERTEX_ENCODING_UNSPECIFIED) continue;
      SCOPED_TRACE(absl::StrCat(v1::VertexEncoding_Name(enc), values ? " with values" : ""));
      v1::ExtractRequest r;
      r.set_name("h");
      r.set_vertex_encoding(enc);
      r.set_with_values(values);
      r.set_chunk_simplices(50);
      client::MeshAssembler assembler(r);
      const v1::ExtractRequest sent = client::MeshAssembler::RequestFor(r);
      EXPECT_NE(sent.vertex_encoding(), v1::VERTEX_ENCODING_UNSPECIFIED);
      ASSERT_OK(StatusOf(c().Extract(sent, [&](const v1::ExtractResponse& m) {
        return assembler.AddSerialized(m.SerializeAsString());
      })));
      ASSERT_OK_AND_ASSIGN(client::ExtractedMesh got, std::move(assembler).Finish());
      ASSERT_OK_AND_ASSIGN(client::ExtractedMesh want, c().ExtractToMesh(r));
      EXPECT_GT(got.chunks, 1u);
      EXPECT_EQ(got.version, want.version);
      EXPECT_EQ(got.mesh.coords, want.mesh.coords);
      EXPECT_EQ(got.mesh.simplices, want.mesh.simplices);
      EXPECT_EQ(got.mesh.level, want.mesh.level);
      EXPECT_EQ(got.mesh.diamond_class, want.mesh.diamond_class);
      EXPECT_EQ(got.vertex_values, want.vertex_values);
      EXPECT_EQ(got.mesh.level.size(), got.mesh.num_simplices());
    }
  }
  client::MeshAssembler bad(v1::ExtractRequest{});
  const absl::Status st = bad.AddSerialized("\xff\xff\xff");
  EXPECT_EQ(st.code(), absl::StatusCode::kInternal);
  EXPECT_THAT(std::string(st.message()), HasSubstr("not an ExtractResponse"));
  v1::ExtractResponse fine;
  EXPECT_EQ(bad.Add(fine).code(), absl::StatusCode::kInternal);
  EXPECT_EQ(std::move(bad).Finish().status().code(), absl::StatusCode::kInternal);
}

TEST_F(ServiceTest, ExtractLevelOfDetail) {
  const int d = 3, N = 5;
  ASSERT_OK_AND_ASSIGN(v1::Mesh m, Create("m", d, N, v1::MESH_KIND_DIAMONDS,
                                          v1::STORAGE_FORM_DIAMOND, "marschner-lobb"));
  v1::RefineRequest e;
  e.set_name("m");
  e.set_request_id(1);
  e.mutable_refine_to_error()->set_epsilon(0.05);
  ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> rr, c().RefineAll({e}));
  ASSERT_OK(RequestStatusToAbsl(rr[0].status()));
  ASSERT_OK_AND_ASSIGN(client::ExtractedMesh full, Extract("m"));
  ASSERT_OK_AND_ASSIGN(client::ExtractedMesh zero,
                       Extract("m", v1::EXTRACT_SOURCE_DIAMOND, 0, nullptr, 0, false, 0.0));
  EXPECT_TRUE(SetOf(zero.mesh) == SetOf(full.mesh));
  size_t last = full.mesh.num_simplices();
  for (double lod : {0.05, 0.1, 0.3, 10.0}) {
    SCOPED_TRACE(lod);
    ASSERT_OK_AND_ASSIGN(client::ExtractedMesh coarse,
                         Extract("m", v1::EXTRACT_SOURCE_DIAMOND, 0, nullptr, 0, false, lod));
    ExpectConforming(coarse.mesh);
    EXPECT_LE(coarse.mesh.num_simplices(), last);
    last = coarse.mesh.num_simplices();
  }
  EXPECT_LT(last, full.mesh.num_simplices());
  EXPECT_CODE(Extract("m", v1::EXTRACT_SOURCE_DIAMOND, 0, nullptr, 0, false, -1.0),
              kInvalidArgument);
  // A negative epsilon is no error bound.
  e.set_request_id(2);
  e.mutable_refine_to_error()->set_epsilon(-0.1);
  ASSERT_OK_AND_ASSIGN(Snapshot before, Take("m"));
  ASSERT_OK_AND_ASSIGN(rr, c().RefineAll({e}));
  EXPECT_CODE(RequestStatusToAbsl(rr[0].status()), kInvalidArgument);
  ExpectUnchanged(before, "a negative epsilon");
}

// DIAMONDS sends the records; the client library expands them into exactly
// what PACKED sends (vertex arrays, simplices, order), for both kinds,
// d = 2..5, whole meshes, boxes, an old version and levels of detail, in
// under a byte per simplex on the wire from 3D on.
TEST_F(ServiceTest, ExtractAsDiamondsGivesWhatPackedGives) {
  for (int d = 2; d <= 5; ++d) {
    SCOPED_TRACE(d);
    const int N = d <= 3 ? 5 : d == 4 ? 3 : 2;
    const std::string cubes = absl::StrCat("cubes", d), diamonds = absl::StrCat("diamonds", d);
    ASSERT_OK_AND_ASSIGN(v1::Mesh mc, Create(cubes, d, N, v1::MESH_KIND_CUBES,
                                             v1::STORAGE_FORM_DIAMOND, "sphere"));
    ASSERT_OK_AND_ASSIGN(CubeMesh sphere, GenerateCubeMesh(d, GeneratorKind::kSphere, N, 1));
    ASSERT_OK(c().UploadCubes(cubes, sphere).status());
    ASSERT_OK_AND_ASSIGN(v1::Mesh md, Create(diamonds, d, N, v1::MESH_KIND_DIAMONDS,
                                             v1::STORAGE_FORM_DIAMOND, "sphere"));
    v1::RefineRequest e;
    e.set_name(diamonds);
    e.set_request_id(1);
    e.mutable_refine_to_error()->set_epsilon(0.02);
    ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> rr, c().RefineAll({e}));
    ASSERT_OK(RequestStatusToAbsl(rr[0].status()));
    v1::Box box;
    for (int k = 0; k < d; ++k) {
      box.add_lo(0.2);
      box.add_hi(k == 0 ? 0.6 : 0.9);
    }
    struct Case {
      std::string name;
      uint64_t version;
      const v1::Box* box;
      double lod;
    };
    for (const Case& cs : {Case{cubes, 0, nullptr, 0}, Case{cubes, 0, &box, 0},
                           Case{cubes, 1, nullptr, 0}, Case{diamonds, 0, nullptr, 0},
                           Case{diamonds, 0, &box, 0}, Case{diamonds, 0, nullptr, 0.1}}) {
      SCOPED_TRACE(absl::StrCat(cs.name, " version ", cs.version, cs.box ? " box" : "",
                                " lod ", cs.lod));
      ASSERT_OK_AND_ASSIGN(client::ExtractedMesh packed,
                           Extract(cs.name, v1::EXTRACT_SOURCE_DIAMOND, cs.version, cs.box, 0,
                                   false, cs.lod, v1::VERTEX_ENCODING_PACKED));
      ASSERT_OK_AND_ASSIGN(client::ExtractedMesh records,
                           Extract(cs.name, v1::EXTRACT_SOURCE_DIAMOND, cs.version, cs.box, 0,
                                   false, cs.lod, v1::VERTEX_ENCODING_DIAMONDS));
      EXPECT_EQ(records.version, packed.version);
      EXPECT_EQ(records.mesh.grid, packed.mesh.grid);
      EXPECT_EQ(records.mesh.coords, packed.mesh.coords);
      EXPECT_EQ(records.mesh.simplices, packed.mesh.simplices);
      EXPECT_GT(packed.mesh.num_simplices(), 0u);
      // The default (no encoding given) is DIAMONDS.
      ASSERT_OK_AND_ASSIGN(client::ExtractedMesh plain,
                           Extract(cs.name, v1::EXTRACT_SOURCE_DIAMOND, cs.version, cs.box, 0,
                                   false, cs.lod));
      EXPECT_EQ(plain.mesh.simplices, packed.mesh.simplices);
      // Unindexed: the same corners from either encoding, and indexed they
      // are the mesh above.
      std::vector<uint64_t> corners[2];
      for (int e = 0; e < 2; ++e) {
        v1::ExtractRequest r;
        r.set_name(cs.name);
        r.set_version(cs.version);
        if (cs.box) *r.mutable_box() = *cs.box;
        r.set_lod_error(cs.lod);
        r.set_vertex_encoding(e == 0 ? v1::VERTEX_ENCODING_DIAMONDS : v1::VERTEX_ENCODING_PACKED);
        ASSERT_OK_AND_ASSIGN(client::ExtractedSimplices got, c().ExtractSimplices(r));
        EXPECT_EQ(got.version, packed.version);
        EXPECT_EQ(got.dim, d);
        EXPECT_EQ(got.grid, packed.mesh.grid);
        EXPECT_EQ(got.num_simplices(), packed.mesh.num_simplices());
        corners[e] = std::move(got.packed);
      }
      EXPECT_EQ(corners[0], corners[1]);
      const SimplexMesh indexed = IndexExpanded(d, packed.mesh.grid, corners[0]);
      EXPECT_EQ(indexed.coords, packed.mesh.coords);
      EXPECT_EQ(indexed.simplices, packed.mesh.simplices);
    }
    // Bytes on the wire per simplex, whole mesh.
    for (const std::string& name : {cubes, diamonds}) {
      v1::ExtractRequest r;
      r.set_name(name);
      r.set_vertex_encoding(v1::VERTEX_ENCODING_DIAMONDS);
      uint64_t bytes = 0, simplices = 0;
      ASSERT_OK(c().Extract(r, [&](const v1::ExtractResponse& resp) {
                   bytes += resp.ByteSizeLong();
                   simplices += resp.diamonds().simplices();
                   EXPECT_FALSE(resp.has_simplices());
                   return absl::OkStatus();
                 }).status());
      ASSERT_GT(simplices, 0u);
      // Triangles are few per diamond (about 1.5): bytes per simplex are
      // higher in 2D.
      EXPECT_LT(double(bytes) / double(simplices), d == 2 ? 2.0 : 1.0)
          << name << ": " << bytes << " bytes, " << simplices << " simplices";
    }
  }
  // What DIAMONDS cannot carry.
  EXPECT_CODE(Extract("cubes3", v1::EXTRACT_SOURCE_DIAMOND, 0, nullptr, 0, true, 0,
                      v1::VERTEX_ENCODING_DIAMONDS),
              kInvalidArgument);
  ASSERT_OK_AND_ASSIGN(v1::Mesh both, Create("both", 3, 3, v1::MESH_KIND_DIAMONDS,
                                             v1::STORAGE_FORM_BOTH));
  EXPECT_CODE(Extract("both", v1::EXTRACT_SOURCE_EXPLICIT, 0, nullptr, 0, false, 0,
                      v1::VERTEX_ENCODING_DIAMONDS),
              kInvalidArgument);
  {
    v1::ExtractRequest r;
    r.set_name("cubes3");
    r.set_with_values(true);
    EXPECT_CODE(c().ExtractSimplices(r), kInvalidArgument);
  }
  // Without an encoding, values and EXPLICIT come as PACKED.
  ASSERT_OK(Extract("cubes3", v1::EXTRACT_SOURCE_DIAMOND, 0, nullptr, 0, true).status());
  ASSERT_OK(Extract("both", v1::EXTRACT_SOURCE_EXPLICIT).status());
}

// --------------------------------------------------------------- stats

TEST_F(ServiceTest, StatsReportsCountsAndBytes) {
  const int d = 3, N = 5;
  ASSERT_OK_AND_ASSIGN(v1::Mesh m, Create("m", d, N, v1::MESH_KIND_CUBES, v1::STORAGE_FORM_BOTH));
  ASSERT_OK_AND_ASSIGN(CubeMesh cubes, GenerateCubeMesh(d, GeneratorKind::kSphere, 5, 1));
  ASSERT_OK(StatusOf(c().UploadCubes("m", cubes)));
  ASSERT_OK_AND_ASSIGN(v1::StatsResponse s, c().Stats("m"));
  ASSERT_OK_AND_ASSIGN(v1::Mesh now, c().GetMesh("m"));
  EXPECT_EQ(s.mesh().SerializeAsString(), now.SerializeAsString());
  CubeModel model(d, N);
  model.Upload(cubes);
  const SimplexSet want = model.Expected();
  EXPECT_EQ(s.mesh().counts().simplices(), want.size());
  EXPECT_EQ(s.mesh().counts().cubes(), model.cubes().cubes.size());
  std::set<v1::StorageForm> forms;
  for (const v1::StorageBytes& b : s.storage()) {
    SCOPED_TRACE(b.ShortDebugString());
    forms.insert(b.form());
    EXPECT_EQ(b.total_bytes(), b.sst_bytes() + b.memtable_bytes());
    EXPECT_GT(b.total_bytes(), 0u);
    EXPECT_NEAR(b.bytes_per_simplex(),
                static_cast<double>(b.total_bytes()) / static_cast<double>(want.size()),
                1e-6 * b.bytes_per_simplex() + 1e-9);
  }
  EXPECT_EQ(forms, (std::set<v1::StorageForm>{v1::STORAGE_FORM_DIAMOND,
                                               v1::STORAGE_FORM_EXPLICIT}));
  ASSERT_OK_AND_ASSIGN(v1::Mesh dm, Create("d", d, N, v1::MESH_KIND_DIAMONDS));
  ASSERT_OK_AND_ASSIGN(v1::StatsResponse ds, c().Stats("d"));
  bool has_diamond = false;
  for (const v1::StorageBytes& b : ds.storage()) {
    has_diamond = has_diamond || b.form() == v1::STORAGE_FORM_DIAMOND;
  }
  EXPECT_TRUE(has_diamond);
  EXPECT_CODE(c().Stats("nothing"), kNotFound);
}

// ---------------------------------------------------------------- auth

TEST_F(ServiceTest, BearerTokenIsRequiredWhenConfigured) {
  const std::string token_file = dir_ + "/token";
  std::ofstream(token_file) << "s3cret-token\n";
  StartServer({"--auth_token_file=" + token_file}, "s3cret-token");
  const MeshClient good = c();
  const MeshClient none = c().WithToken(std::nullopt);
  const MeshClient wrong = c().WithToken("wrong-token");
  ASSERT_OK_AND_ASSIGN(v1::Mesh m, Create("m", 3, 3, v1::MESH_KIND_CUBES));
  for (const MeshClient* bad : {&none, &wrong}) {
    SCOPED_TRACE(bad == &none ? "no token" : "wrong token");
    EXPECT_CODE(bad->CreateMesh(client::CreateMeshRequestOf("x", 3, 3, v1::MESH_KIND_CUBES,
                                                            v1::STORAGE_FORM_DIAMOND)),
                kUnauthenticated);
    EXPECT_CODE(bad->GetMesh("m"), kUnauthenticated);
    EXPECT_CODE(bad->ListMeshes(), kUnauthenticated);
    EXPECT_CODE(bad->Stats("m"), kUnauthenticated);
    EXPECT_CODE(bad->DeleteMesh("m"), kUnauthenticated);
    v1::ExtractRequest er;
    er.set_name("m");
    EXPECT_CODE(bad->ExtractToMesh(er), kUnauthenticated);
    CubeMesh root;
    root.dim = 3;
    root.cubes.push_back(Cube{});
    EXPECT_CODE(bad->UploadCubes("m", root), kUnauthenticated);
    EXPECT_CODE(bad->UploadVolume("m", {2, 2, 2}, std::vector<float>(8)), kUnauthenticated);
    EXPECT_CODE(bad->RefineAll({PointRequest("m", {0.3, 0.3, 0.3}, 2, 1)}), kUnauthenticated);
  }
  EXPECT_CODE(c().GetMesh("x"), kNotFound);
  ASSERT_OK_AND_ASSIGN(v1::Mesh still, good.GetMesh("m"));
  EXPECT_EQ(still.version(), m.version());
  ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> rr,
                       good.RefineAll({PointRequest("m", {0.3, 0.3, 0.3}, 2, 1)}));
  EXPECT_OK(RequestStatusToAbsl(rr[0].status()));
  EXPECT_OK(StatusOf(good.ListMeshes()));
}

TEST_F(ServiceTest, TlsWithTheServersCertificate) {
  if (std::system("command -v openssl >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "openssl is not installed: cannot make a test certificate";
  }
  const std::string cert = dir_ + "/cert.pem", key = dir_ + "/key.pem";
  const std::string cmd = "openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=localhost"
                          " -addext subjectAltName=IP:127.0.0.1,DNS:localhost -keyout '" +
                          key + "' -out '" + cert + "' >'" + dir_ + "/openssl.log' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "openssl failed";
  server_.set_tls_ca(cert);
  StartServer({"--tls_cert=" + cert, "--tls_key=" + key});
  ASSERT_OK_AND_ASSIGN(v1::Mesh m, Create("m", 3, 3, v1::MESH_KIND_DIAMONDS));
  ASSERT_OK_AND_ASSIGN(SimplexSet s, ExtractSet("m"));
  EXPECT_EQ(s.size(), 6u);
  // A plaintext client gets nowhere. (Options set by member: g++ 12 warns
  // on designated initializers that skip members.) The deadline is far
  // beyond the refusal's time: a 3 s one lost the race once under ASan on
  // a loaded machine (DEADLINE_EXCEEDED instead of UNAVAILABLE).
  client::ClientOptions plaintext;
  plaintext.deadline = std::chrono::seconds(30);
  ASSERT_OK_AND_ASSIGN(MeshClient plain, MeshClient::Connect(server_.address(), plaintext));
  EXPECT_CODE(plain.GetMesh("m"), kUnavailable);
  // The CLI with --tls-ca.
  const std::string cli = "'" DIAMESH_CLI "' health --tls-ca '" + cert + "' --server " +
                          server_.address() + " >/dev/null 2>&1";
  EXPECT_EQ(std::system(cli.c_str()), 0);
  // A missing root certificate file is a local error; so is one that holds
  // no certificate.
  client::ClientOptions missing_root;
  missing_root.tls_root_cert_file = dir_ + "/none.pem";
  EXPECT_CODE(MeshClient::Connect(server_.address(), missing_root), kNotFound);
  client::ClientOptions key_as_root;
  key_as_root.tls_root_cert_file = key;
  EXPECT_CODE(MeshClient::Connect(server_.address(), key_as_root), kInvalidArgument);
  // The CLI says in words which side wants TLS.
  auto cli_err = [&](const std::string& flags, int want) {
    const std::string err = dir_ + "/cli.err";
    const std::string c = "'" DIAMESH_CLI "' health --timeout 30 " + flags + " --server " +
                          server_.address() + " >/dev/null 2>'" + err + "'";
    const int rc = std::system(c.c_str());
    EXPECT_EQ(WEXITSTATUS(rc), want) << flags;
    std::stringstream in;
    in << std::ifstream(err).rdbuf();
    const std::string text = in.str();
    // One line: gRPC's own log lines are not shown.
    EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << text;
    return text;
  };
  EXPECT_THAT(cli_err("", 3), HasSubstr("closed the connection (socket closed): if it serves "
                                        "TLS, connect with --tls-ca FILE"));
  EXPECT_THAT(cli_err("--tls-ca '" + key + "'", 2),
              AllOf(::testing::StartsWith("diamesh: '"), HasSubstr("holds no PEM certificate")));
  server_.set_tls_ca("");
  StartServer({});
  EXPECT_THAT(cli_err("--tls-ca '" + cert + "'", 3),
              HasSubstr("does not speak TLS: connect without --tls-ca, or start diameshd with "
                        "--tls-cert and --tls-key"));
}

// ------------------------------------------------------------ lifecycle

// A port already taken: one line says so, exit 1, and the data directory
// the start would have made is not left behind.
TEST_F(ServiceTest, PortTakenSaysSoAndLeavesNoDataDirectory) {
  const std::string data = dir_ + "/never-made", err = dir_ + "/taken.err";
  const std::string cmd = absl::StrCat("'" DIAMESHD "' --listen=127.0.0.1:", server_.port(),
                                       " --data-dir=", data, " --quiet 2>'", err, "'");
  const int rc = std::system(cmd.c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 1);
  std::stringstream text_in;
  text_in << std::ifstream(err).rdbuf();
  const std::string text = text_in.str();
  EXPECT_THAT(text, HasSubstr("cannot listen on 127.0.0.1:"));
  EXPECT_THAT(text, HasSubstr("the port is in use"));
  EXPECT_FALSE(fs::exists(data));
  // The server that holds the port is unharmed.
  EXPECT_OK(c().ListMeshes().status());
}

TEST_F(ServiceTest, SigtermShutsDownCleanlyAndTheDataPersists) {
  ASSERT_OK_AND_ASSIGN(v1::Mesh m, Create("m", 3, 4, v1::MESH_KIND_DIAMONDS, v1::STORAGE_FORM_BOTH));
  ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> rr,
                       c().RefineAll({DiamondRequest("m", 3, Point{4, 4, 4}, false, 1),
                                      DiamondRequest("m", 3, Point{12, 4, 8}, false, 2)}));
  for (const auto& r : rr) ASSERT_OK(RequestStatusToAbsl(r.status()));
  ASSERT_OK_AND_ASSIGN(Snapshot before, Take("m"));
  const int status = server_.Kill(SIGTERM);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << "diameshd after SIGTERM: " << server_.exit_description() << "\n" << server_.Log();
  StartServer({});
  ExpectUnchanged(before, "after a restart");
  ASSERT_OK_AND_ASSIGN(SimplexSet es, ExtractSet("m", v1::EXTRACT_SOURCE_EXPLICIT));
  EXPECT_TRUE(es == before.simplices);
}

// ----------------------------------------------------------------- CLI

struct CliResult {
  int status = -1;
  std::string out, err;
};

class ServiceCliTest : public ServiceTest {
 protected:
  // diamesh ARGS against the test's server.
  CliResult Run(const std::string& args) { return RunBare(args + " --server " + server_.address()); }
  // diamesh ARGS as they are (their own --server, or none).
  CliResult RunBare(const std::string& args) {
    const std::string cmd = "cd '" + dir_ + "' && '" DIAMESH_CLI "' " + args + " >'" + dir_ +
                            "/stdout' 2>'" + dir_ + "/stderr' </dev/null";
    const int rc = std::system(cmd.c_str());
    CliResult r;
    r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
    r.out = Slurp(dir_ + "/stdout");
    r.err = Slurp(dir_ + "/stderr");
    return r;
  }
  static std::string Slurp(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  void Write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ + "/" + name, std::ios::binary) << text;
  }
};

TEST_F(ServiceCliTest, SubcommandsAgainstTheServer) {
  CliResult r = Run("health");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("SERVING"));
  r = Run("create --name m --dim 3 --max-level 4 --kind cubes --storage both");
  ASSERT_EQ(r.status, 0) << r.err;
  r = Run("create --name m --dim 3 --max-level 4 --kind cubes");
  EXPECT_EQ(r.status, 3);
  EXPECT_THAT(r.err, ::testing::StartsWith("diamesh: ALREADY_EXISTS: "));
  r = Run("create --name bad --dim 9 --max-level 4 --kind cubes");
  EXPECT_EQ(r.status, 3);
  EXPECT_THAT(r.err, ::testing::StartsWith("diamesh: INVALID_ARGUMENT: "));

  ASSERT_OK_AND_ASSIGN(CubeMesh cubes, GenerateCubeMesh(3, GeneratorKind::kPoint, 3, 2));
  {
    std::ofstream out(dir_ + "/in.cubes");
    WriteCubes(cubes, out);
  }
  r = Run("upload --name m --cubes in.cubes --chunk 5");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "") << "no progress without a TTY";
  Write("reqs.txt",
        "# requests\n"
        "point 0.3 0.3 0.3 level 4\n"
        "\n"
        "box 0.61 0.61 0.61 0.77 0.77 0.77 level 4   # a comment\n");
  r = Run("refine --name m --requests reqs.txt");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("1 OK version 3"));
  EXPECT_THAT(r.out, HasSubstr("2 OK version 4"));
  r = Run("refine --name m --point 0.8,0.2,0.3 --level 2 --point 0.1,0.9,0.4 --level 3");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("1 OK version"));
  EXPECT_THAT(r.out, HasSubstr("2 OK version"));
  CubeModel model(3, 4);
  model.Upload(cubes);
  model.RefinePoint({0.3, 0.3, 0.3}, 4);
  model.RefineBox({0.61, 0.61, 0.61}, {0.77, 0.77, 0.77}, 4);
  model.RefinePoint({0.8, 0.2, 0.3}, 2);
  model.RefinePoint({0.1, 0.9, 0.4}, 3);
  // A failed request: exit 1 and its code.
  r = Run("refine --name m --point 0.3,0.3,0.3 --level 99");
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_THAT(r.out, HasSubstr("1 INVALID_ARGUMENT version"));
  // Bad local input: exit 2 with the line.
  Write("bad.txt", "point 0.3 0.3 0.3 level 2\nrefine everything\n");
  r = Run("refine --name m --requests bad.txt");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("bad.txt:2: unknown request 'refine'"));
  r = Run("refine --name m --point 0.3,0.3,0.3");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("--level"));

  r = Run("extract --name m --out m.simplices --chunk 100");
  ASSERT_EQ(r.status, 0) << r.err;
  {
    std::ifstream in(dir_ + "/m.simplices");
    absl::StatusOr<SimplexMesh> file = ReadSimplices(in, "m.simplices");
    ASSERT_TRUE(file.ok()) << file.status();
    EXPECT_TRUE(SetOf(*file) == model.Expected());
    ExpectConforming(*file);
  }
  r = Run("extract --name m --out m.vtu --source explicit");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::file_size(dir_ + "/m.vtu") > 0);
  EXPECT_FALSE(fs::exists(dir_ + "/m.vtu.tmp"));
  r = Run("extract --name nothing --out x.simplices");
  EXPECT_EQ(r.status, 3);
  EXPECT_THAT(r.err, ::testing::StartsWith("diamesh: NOT_FOUND: "));
  EXPECT_FALSE(fs::exists(dir_ + "/x.simplices"));
  r = Run("extract --name m --out m.obj");
  EXPECT_EQ(r.status, 2);

  r = Run("stats --name m --json");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("\"explicit_over_diamond\""));
  EXPECT_THAT(r.out, HasSubstr(absl::StrCat("\"simplices\": ", model.Expected().size())));
  r = Run("stats --name m");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("explicit / diamond"));
  r = Run("list");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("m: CUBES dim 3"));
  r = Run("delete --name m");
  ASSERT_EQ(r.status, 0) << r.err;
  r = Run("delete --name m");
  EXPECT_EQ(r.status, 3);
  EXPECT_THAT(r.err, ::testing::StartsWith("diamesh: NOT_FOUND: "));

  // Diamonds and a volume.
  r = Run("create --name h --dim 3 --max-level 3 --kind diamonds --field uploaded");
  ASSERT_EQ(r.status, 0) << r.err;
  {
    std::ofstream vol(dir_ + "/v.raw", std::ios::binary);
    for (int i = 0; i < 9 * 9 * 9; ++i) vol.put(static_cast<char>(i % 251));
  }
  r = Run("upload --name h --volume v.raw --dims 9,9,9 --type uint8");
  ASSERT_EQ(r.status, 0) << r.err;
  r = Run("upload --name h --volume v.raw --dims 9,9,8 --type uint8");
  EXPECT_EQ(r.status, 2) << "the file has more bytes than the dims say";
  r = Run("refine --name h --diamond 4,4,4 --diamond 2,2,2 --coarsen 2,2,2 --error 0.1");
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("4 OK"));
  r = Run("extract --name h --out h.simplices --values");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir_ + "/h.simplices.values"));
  // Into a .vtu, the values are its point data.
  r = Run("extract --name h --out h.vtu --values");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("point data"));
  EXPECT_THAT(Slurp(dir_ + "/h.vtu"), AllOf(HasSubstr("<PointData Scalars=\"value\">"),
                                            HasSubstr("Name=\"level\""),
                                            HasSubstr("Name=\"diamond_class\"")));
  EXPECT_FALSE(fs::exists(dir_ + "/h.vtu.values"));
  // A 4D mesh is viewable through exact slices: one frame, or a series.
  r = Run("create --name q --dim 4 --max-level 3 --kind diamonds --field sphere");
  ASSERT_EQ(r.status, 0) << r.err;
  r = Run("extract --name q --out q.vtu");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("cut it with --slice t=VALUE"));
  r = Run("extract --name q --out q.vtu --slice t=0.5 --values");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(Slurp(dir_ + "/q.vtu"), AllOf(HasSubstr("<PointData Scalars=\"value\">"),
                                            HasSubstr("NumberOfCells=")));
  r = Run("extract --name q --out - --values");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("--values with --out -"));
  r = Run("extract --name q --out q.pvd --series t=3");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(Slurp(dir_ + "/q.pvd"), HasSubstr("file=\"q_0002.vtu\""));
  EXPECT_TRUE(fs::exists(dir_ + "/q_0002.vtu"));

  // No server there: UNAVAILABLE, exit 3.
  const std::string cmd = "'" DIAMESH_CLI "' health --timeout 2 --server 127.0.0.1:" +
                          std::to_string(FreePort()) + " >/dev/null 2>'" + dir_ + "/stderr'";
  const int rc = std::system(cmd.c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 3);
  const std::string unreachable = Slurp(dir_ + "/stderr");
  if (unreachable.find("UNAVAILABLE") != std::string::npos) {
    // In words: the address, why, and what to check.
    EXPECT_THAT(unreachable, HasSubstr("cannot reach diameshd at 127.0.0.1:"));
    EXPECT_THAT(unreachable, HasSubstr("(connection refused): is it running?"));
  }
  EXPECT_THAT(unreachable,
              ::testing::AnyOf(HasSubstr("diamesh: UNAVAILABLE: "),
                               HasSubstr("diamesh: DEADLINE_EXCEEDED: ")));
}

// extract into .diamonds writes the records as the server holds them: the
// file decodes, offline, to the mesh that extract writes as .simplices,
// whole or in a box.
TEST_F(ServiceCliTest, ExtractToDiamonds) {
  ASSERT_EQ(Run("create --name h --dim 3 --max-level 5 --kind diamonds --field sphere").status, 0);
  ASSERT_EQ(Run("refine --name h --error 0.05 --relative --quiet").status, 0);
  for (const std::string box : {"", " --box 0.1,0.2,0.3,0.6,0.7,0.9"}) {
    SCOPED_TRACE(box);
    CliResult r = Run("extract --name h --out h.diamonds" + box);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_THAT(r.out, HasSubstr("diamond records"));
    ASSERT_EQ(Run("extract --name h --out h.simplices" + box).status, 0);
    r = RunBare("decode --in h.diamonds --out d.simplices");
    ASSERT_EQ(r.status, 0) << r.err;
    std::ifstream a(dir_ + "/h.simplices"), b(dir_ + "/d.simplices");
    ASSERT_OK_AND_ASSIGN(SimplexMesh extracted, ReadSimplices(a, "h.simplices"));
    ASSERT_OK_AND_ASSIGN(SimplexMesh decoded, ReadSimplices(b, "d.simplices"));
    EXPECT_GT(extracted.num_simplices(), 0u);
    EXPECT_TRUE(SetOf(extracted) == SetOf(decoded));
    // Every validator passes on the whole mesh; a box's part does not fill
    // the domain, which check reports (exit 1).
    EXPECT_EQ(RunBare("check --mesh h.diamonds").status, box.empty() ? 0 : 1);
  }
  CliResult r = Run("extract --name h --out h.diamonds --values");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("drop --values"));
}

// Local mistakes are said without gRPC code names, exit 2; health knows
// unknown services and waits when asked; a listener that is not gRPC is
// given up on at the deadline.
TEST_F(ServiceCliTest, ClientErrorsInWords) {
  auto run = [&](const std::string& args) { return RunBare(args); };
  for (const std::string bad : {"notaport", "host:0", "host:99999", "::1:5", ":50051"}) {
    const CliResult r = run("list --server " + bad);
    EXPECT_EQ(r.status, 2) << bad;
    EXPECT_THAT(r.err, AllOf(::testing::StartsWith("diamesh: --server '" + bad + "': expected "
                                                   "HOST:PORT"),
                             ::testing::Not(HasSubstr("INVALID_ARGUMENT"))));
  }
  EXPECT_EQ(run("list --server [::1]:" + std::to_string(FreePort()) + " --timeout 5").status, 3);
  CliResult r = Run("list --token-file none.token");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, AllOf(::testing::StartsWith("diamesh: cannot open 'none.token': "),
                           ::testing::Not(HasSubstr("NOT_FOUND"))));
  // An upload of another dimension says exactly that.
  ASSERT_EQ(Run("create --name c3 --dim 3 --max-level 4 --kind cubes").status, 0);
  ASSERT_OK_AND_ASSIGN(CubeMesh square, GenerateCubeMesh(2, GeneratorKind::kSphere, 3, 1));
  {
    std::ofstream f(dir_ + "/square.cubes");
    WriteCubes(square, f);
  }
  r = Run("upload --name c3 --cubes square.cubes");
  EXPECT_EQ(r.status, 3);
  EXPECT_THAT(r.err, HasSubstr("the cubes have dim 2; mesh 'c3' has dim 3"));
  // Axes and coordinates are counted from 1, as the CLI counts them.
  r = Run("refine --name c3 --point 0.5,1.5,0.5 --level 2");
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_THAT(r.out, HasSubstr("coordinate 2 = 1.5 is outside [0, 1]"));
  r = Run("extract --name c3 --out box.simplices --box 0,0,0.6,1,1,0.5");
  EXPECT_THAT(r.err, HasSubstr("axis 3: [0.6, 0.5] is not an interval"));
  r = Run("list --timeout -1");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("--timeout -1 is not a number of seconds"));

  r = Run("health --service diamesh.v1.MeshService");
  EXPECT_EQ(r.status, 0) << r.err;
  r = Run("health --service no.such.Service");
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.out, "SERVICE_UNKNOWN\n");
  EXPECT_THAT(r.err, HasSubstr("has no service 'no.such.Service'"));
  // --wait against a running server answers at once; against nothing, it
  // gives up after the wait.
  const auto t0 = std::chrono::steady_clock::now();
  r = Run("health --wait 20");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(10));
  const auto t1 = std::chrono::steady_clock::now();
  r = run("health --wait 1 --server 127.0.0.1:" + std::to_string(FreePort()));
  EXPECT_EQ(r.status, 3);
  EXPECT_GE(std::chrono::steady_clock::now() - t1, std::chrono::milliseconds(900));
  EXPECT_THAT(r.err, HasSubstr("not healthy within 1 s"));

  // A TCP listener that never speaks: --timeout bounds the wait.
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(::listen(fd, 8), 0);
  socklen_t len = sizeof addr;
  ASSERT_EQ(::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len), 0);
  const auto t2 = std::chrono::steady_clock::now();
  r = run("list --timeout 1 --server 127.0.0.1:" + std::to_string(ntohs(addr.sin_port)));
  ::close(fd);
  EXPECT_EQ(r.status, 3);
  EXPECT_LT(std::chrono::steady_clock::now() - t2, std::chrono::seconds(10));
  EXPECT_THAT(r.err, HasSubstr("DEADLINE_EXCEEDED"));
}

}  // namespace
}  // namespace diamesh::testing
