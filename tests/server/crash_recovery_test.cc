// The kill -9 test: a real diameshd --sync is killed with SIGKILL at random
// moments (fixed seeds) while a client streams refinements, and restarted
// on the same data directory. No acknowledged request may be lost and no
// request may be half applied: the recovered mesh is exactly the first k
// requests, k the acknowledged count or one more (the one in flight).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "core/cubes/cube_mesh_generators.h"
#include "core/cubes/cube_tree.h"
#include "tests/server/service_fixture.h"

namespace diamesh::testing {
namespace {

namespace fs = std::filesystem;

constexpr int kDim = 3;
constexpr int kDiamondGrid = 5;  // DIAMONDS: 33^3 vertices
constexpr int kCubeLevel = 6;    // CUBES: cubes down to level 6, grid 7
constexpr size_t kRequests = 4000;

// A round's mesh and its requests, each of which changes the mesh (so that
// version = 1 + the number of requests applied).
struct Round {
  std::string name;
  v1::MeshKind kind;
  std::vector<v1::RefineRequest> requests;
  size_t applied = 0;  // k, once recovered
};

Round MakeRound(int index, uint64_t seed) {
  Round r;
  r.name = absl::StrCat("round", index);
  r.kind = index % 2 == 0 ? v1::MESH_KIND_DIAMONDS : v1::MESH_KIND_CUBES;
  std::mt19937_64 rng(seed);
  if (r.kind == v1::MESH_KIND_DIAMONDS) {
    DiamondHierarchy h = *DiamondHierarchy::Create(kDim, kDiamondGrid);
    for (size_t i = 0; i < kRequests; ++i) {
      Point p;
      int tries = 0;
      do {
        p = RandomRefinableCentre(kDim, kDiamondGrid, rng);
      } while (h.IsRefined(p) && ++tries < 1000);
      if (h.IsRefined(p)) break;
      h.Refine(p).IgnoreError();
      r.requests.push_back(DiamondRequest(r.name, kDim, p, false, i + 1));
    }
  } else {
    CubeMesh root;
    root.dim = kDim;
    root.cubes.push_back(Cube{});
    CubeTree t = *CubeTree::Create(root, kCubeLevel);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (size_t i = 0; i < kRequests; ++i) {
      std::vector<double> x(kDim);
      Cube leaf;
      int tries = 0;
      do {
        Point cell{};
        for (int k = 0; k < kDim; ++k) {
          x[k] = u(rng);
          cell[k] = static_cast<uint32_t>(x[k] * (1 << kCubeLevel));
        }
        leaf = t.Locate(cell);
      } while (leaf.level >= kCubeLevel && ++tries < 1000);
      if (leaf.level >= kCubeLevel) break;
      t.Split(leaf).IgnoreError();
      r.requests.push_back(PointRequest(r.name, x, leaf.level + 1, i + 1));
    }
  }
  return r;
}

// The mesh after the first k requests of the round, offline.
SimplexSet Replay(const Round& r, size_t k) {
  if (r.kind == v1::MESH_KIND_DIAMONDS) {
    DiamondHierarchy h = *DiamondHierarchy::Create(kDim, kDiamondGrid);
    for (size_t i = 0; i < k; ++i) {
      Point p{};
      for (int j = 0; j < kDim; ++j) p[j] = r.requests[i].refine_diamond().centre(j);
      h.Refine(p).IgnoreError();
    }
    return ExpectedDiamonds(h);
  }
  CubeMesh root;
  root.dim = kDim;
  root.cubes.push_back(Cube{});
  CubeTree t = *CubeTree::Create(root, kCubeLevel);
  for (size_t i = 0; i < k; ++i) {
    const v1::RefinePoint& rp = r.requests[i].refine_point();
    Point cell{};
    for (int j = 0; j < kDim; ++j) cell[j] = static_cast<uint32_t>(rp.point(j) * (1 << kCubeLevel));
    while (true) {
      const Cube leaf = t.Locate(cell);
      if (leaf.level >= rp.level()) break;
      t.Split(leaf).IgnoreError();
    }
  }
  TriangulateOptions o;
  o.grid = kCubeLevel + 1;
  return SetOf(*Triangulate(t.ToMesh(), o));
}

// What the streaming thread saw.
struct Acks {
  std::mutex mu;
  std::vector<v1::RefineResponse> responses;  // in order
  size_t sent = 0;
  std::string error;  // a failed request (none expected)
};

void Stream(const MeshClient& client, const Round& r, Acks& acks) {
  std::unique_ptr<client::RefineSession> s = client.Refine();
  for (const v1::RefineRequest& req : r.requests) {
    {
      std::lock_guard<std::mutex> l(acks.mu);
      ++acks.sent;
    }
    if (!s->Send(req)) break;
    v1::RefineResponse resp;
    if (!s->Read(&resp)) break;
    std::lock_guard<std::mutex> l(acks.mu);
    const absl::Status st = client::RequestStatusToAbsl(resp.status());
    if (!st.ok() && acks.error.empty()) {
      acks.error = absl::StrCat("request ", resp.request_id(), ": ", st.ToString());
    }
    acks.responses.push_back(std::move(resp));
  }
  s->Cancel();
}

TEST(CrashRecoveryTest, KillNineLosesNoAcknowledgedRequestAndLeavesNoPartialOne) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string dir = MakeTempDir("diamesh_crash");
  ASSERT_FALSE(dir.empty());
  const std::string data = dir + "/data", log = dir + "/server.log";
  ServerProcess server{DIAMESHD};
  constexpr int kRounds = 6;
  std::vector<Round> rounds;
  std::mt19937_64 timing(20240601);
  for (int round = 0; round < kRounds; ++round) {
    SCOPED_TRACE(absl::StrCat("round ", round));
    ASSERT_OK(server.Start(data, log, {"--sync=true"}));
    ASSERT_OK_AND_ASSIGN(MeshClient c, server.Client());
    // Earlier rounds' meshes survived this restart too.
    for (const Round& old : rounds) {
      ASSERT_OK_AND_ASSIGN(v1::Mesh m, c.GetMesh(old.name));
      EXPECT_EQ(m.version(), 1 + old.applied) << old.name;
    }
    rounds.push_back(MakeRound(round, 1000 + round));
    Round& r = rounds.back();
    ASSERT_GT(r.requests.size(), 500u);
    ASSERT_OK_AND_ASSIGN(
        v1::Mesh created,
        c.CreateMesh(client::CreateMeshRequestOf(
            r.name, kDim, r.kind == v1::MESH_KIND_DIAMONDS ? kDiamondGrid : kCubeLevel, r.kind,
            v1::STORAGE_FORM_BOTH)));
    ASSERT_EQ(created.version(), 1u);

    Acks acks;
    std::thread streamer([&] { Stream(c, r, acks); });
    const int delay_ms = 50 + static_cast<int>(timing() % 451);
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    const int status = server.Kill(SIGKILL);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
        << "diameshd ended before the kill: " << server.exit_description() << "\n"
        << server.Log();
    streamer.join();
    EXPECT_EQ(acks.error, "");
    const size_t acked = acks.responses.size();
    EXPECT_GT(acked, 0u) << "no request was acknowledged in " << delay_ms << " ms";
    for (size_t i = 0; i < acked; ++i) {
      ASSERT_EQ(acks.responses[i].request_id(), r.requests[i].request_id());
      ASSERT_EQ(acks.responses[i].version(), 2 + i) << "each request commits one version";
    }

    ASSERT_OK(server.Start(data, log, {"--sync=true"}));
    ASSERT_OK_AND_ASSIGN(c, server.Client());
    ASSERT_OK_AND_ASSIGN(v1::Mesh m, c.GetMesh(r.name));
    const uint64_t recovered = m.version();
    ASSERT_GE(recovered, 1u);
    const size_t k = recovered - 1;
    std::cerr << "round " << round << ": killed after " << delay_ms << " ms, " << acked
              << " acknowledged of " << acks.sent << " sent, recovered " << k << "\n";
    if (acked) {
      EXPECT_LE(acks.responses.back().version(), recovered) << "an acknowledged request was lost";
    }
    EXPECT_GE(k, acked) << "an acknowledged request was lost";
    EXPECT_LE(k, acked + 1) << "more requests applied than were sent unanswered";
    EXPECT_LE(k, acks.sent);
    r.applied = k;
    const SimplexSet want = Replay(r, k);
    for (v1::ExtractSource src : {v1::EXTRACT_SOURCE_DIAMOND, v1::EXTRACT_SOURCE_EXPLICIT}) {
      SCOPED_TRACE(v1::ExtractSource_Name(src));
      v1::ExtractRequest er;
      er.set_name(r.name);
      er.set_source(src);
      ASSERT_OK_AND_ASSIGN(client::ExtractedMesh got, c.ExtractToMesh(er));
      EXPECT_EQ(got.version, recovered);
      EXPECT_OK(CheckConforming(got.mesh));
      EXPECT_OK(CheckVolume(got.mesh));
      EXPECT_TRUE(SetOf(got.mesh) == want)
          << "the recovered mesh is not the first " << k << " requests: " << SetOf(got.mesh).size()
          << " simplices vs " << want.size();
    }
    EXPECT_EQ(m.counts().simplices(), want.size());
    // The recovered mesh takes more requests.
    if (k < r.requests.size()) {
      ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> more, c.RefineAll({r.requests[k]}));
      EXPECT_OK(client::RequestStatusToAbsl(more[0].status()));
      EXPECT_EQ(more[0].version(), recovered + 1);
      r.applied = k + 1;
    }
    server.Kill(SIGKILL);
  }
  // A last restart: everything is still there.
  ASSERT_OK(server.Start(data, log, {"--sync=true"}));
  ASSERT_OK_AND_ASSIGN(MeshClient c, server.Client());
  for (const Round& r : rounds) {
    v1::ExtractRequest er;
    er.set_name(r.name);
    ASSERT_OK_AND_ASSIGN(client::ExtractedMesh got, c.ExtractToMesh(er));
    EXPECT_EQ(got.version, 1 + r.applied) << r.name;
    EXPECT_TRUE(SetOf(got.mesh) == Replay(r, r.applied)) << r.name;
  }
  const int status = server.Kill(SIGTERM);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << server.exit_description();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(60));
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

}  // namespace
// Meshes open on first use after a restart: until then ListMeshes and
// GetMesh answer from the stored descriptors, the same as before the
// restart; the first Extract opens each mesh, which then gives the same
// simplices and descriptor as before.
TEST(CrashRecoveryTest, MeshesOpenOnFirstUseAfterARestartAsTheyWere) {
  const std::string dir = MakeTempDir("diamesh_lazy");
  ASSERT_FALSE(dir.empty());
  const std::string data = dir + "/data", log = dir + "/server.log";
  ServerProcess server{DIAMESHD};
  ASSERT_OK(server.Start(data, log, {}));
  std::vector<std::string> names;
  std::vector<v1::Mesh> descriptors;
  std::vector<SimplexSet> sets;
  v1::ListMeshesResponse listed;
  {
    ASSERT_OK_AND_ASSIGN(MeshClient c, server.Client());
    ASSERT_OK(c.CreateMesh(client::CreateMeshRequestOf("cubes", 3, 5, v1::MESH_KIND_CUBES,
                                                       v1::STORAGE_FORM_BOTH, "sphere"))
                  .status());
    ASSERT_OK_AND_ASSIGN(CubeMesh sphere, GenerateCubeMesh(3, GeneratorKind::kSphere, 4, 1));
    ASSERT_OK(c.UploadCubes("cubes", sphere).status());
    ASSERT_OK(c.CreateMesh(client::CreateMeshRequestOf("diamonds", 4, 3, v1::MESH_KIND_DIAMONDS,
                                                       v1::STORAGE_FORM_DIAMOND, "sphere"))
                  .status());
    v1::RefineRequest e;
    e.set_name("diamonds");
    e.set_request_id(1);
    e.mutable_refine_to_error()->set_epsilon(0.05);
    ASSERT_OK_AND_ASSIGN(std::vector<v1::RefineResponse> rr, c.RefineAll({e}));
    ASSERT_OK(client::RequestStatusToAbsl(rr[0].status()));
    ASSERT_OK(c.CreateMesh(client::CreateMeshRequestOf("plain", 2, 4, v1::MESH_KIND_DIAMONDS,
                                                       v1::STORAGE_FORM_EXPLICIT))
                  .status());
    for (const std::string name : {"cubes", "diamonds", "plain"}) {
      names.push_back(name);
      ASSERT_OK_AND_ASSIGN(v1::Mesh m, c.GetMesh(name));
      descriptors.push_back(m);
      v1::ExtractRequest er;
      er.set_name(name);
      if (name == "plain") er.set_source(v1::EXTRACT_SOURCE_EXPLICIT);
      ASSERT_OK_AND_ASSIGN(client::ExtractedMesh got, c.ExtractToMesh(er));
      sets.push_back(SetOf(got.mesh));
    }
    ASSERT_OK_AND_ASSIGN(std::vector<v1::Mesh> all, c.ListMeshes());
    for (const v1::Mesh& m : all) *listed.add_meshes() = m;
  }
  const int stopped = server.Kill(SIGTERM);
  ASSERT_TRUE(WIFEXITED(stopped) && WEXITSTATUS(stopped) == 0) << server.exit_description();
  ASSERT_OK(server.Start(data, log, {}));
  ASSERT_OK_AND_ASSIGN(MeshClient c, server.Client());
  auto opened = [&] {
    std::ifstream in(log);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    // Only this run's lines: after the last start.
    const size_t start = text.rfind("event=listening");
    const std::string tail = start == std::string::npos ? text : text.substr(start);
    size_t n = 0;
    for (size_t at = tail.find("event=opened"); at != std::string::npos;
         at = tail.find("event=opened", at + 1)) {
      ++n;
    }
    return n;
  };
  ASSERT_OK_AND_ASSIGN(std::vector<v1::Mesh> all, c.ListMeshes());
  ASSERT_EQ(all.size(), static_cast<size_t>(listed.meshes_size()));
  for (size_t i = 0; i < all.size(); ++i) {
    EXPECT_EQ(all[i].SerializeAsString(), listed.meshes(static_cast<int>(i)).SerializeAsString())
        << all[i].name();
  }
  for (size_t i = 0; i < names.size(); ++i) {
    ASSERT_OK_AND_ASSIGN(v1::Mesh m, c.GetMesh(names[i]));
    EXPECT_EQ(m.SerializeAsString(), descriptors[i].SerializeAsString()) << names[i];
  }
  EXPECT_EQ(opened(), 0u) << "ListMeshes and GetMesh opened a mesh";
  for (size_t i = 0; i < names.size(); ++i) {
    v1::ExtractRequest er;
    er.set_name(names[i]);
    if (names[i] == "plain") er.set_source(v1::EXTRACT_SOURCE_EXPLICIT);
    ASSERT_OK_AND_ASSIGN(client::ExtractedMesh got, c.ExtractToMesh(er));
    EXPECT_TRUE(SetOf(got.mesh) == sets[i]) << names[i];
    ASSERT_OK_AND_ASSIGN(v1::Mesh m, c.GetMesh(names[i]));
    EXPECT_EQ(m.SerializeAsString(), descriptors[i].SerializeAsString()) << names[i] << " opened";
  }
  EXPECT_EQ(opened(), names.size());
  const int status = server.Kill(SIGTERM);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << server.exit_description();
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

}  // namespace diamesh::testing
