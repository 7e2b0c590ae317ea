// Several clients refine one mesh at once (each on its own channel and
// stream) while another extracts it. The outcome must be some serial
// order: the versions the server acknowledges are distinct and consecutive,
// replaying the requests in version order offline gives every response's
// change and the final mesh, and every extraction is the replayed state at
// its version.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <map>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "tests/server/service_fixture.h"

namespace diamesh::testing {
namespace {

namespace fs = std::filesystem;

struct Answer {
  v1::RefineRequest request;
  v1::RefineResponse response;
};

class ConcurrencyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = MakeTempDir("diamesh_concurrency");
    ASSERT_FALSE(dir_.empty());
    ASSERT_OK(server_.Start(dir_ + "/data", dir_ + "/server.log"));
  }
  void TearDown() override {
    server_.Kill(SIGKILL);
    if (!HasFailure()) fs::remove_all(dir_);
  }

  // Runs the writers (each sends its requests on its own stream, pipelined
  // in batches) and one reader extracting repeatedly until they are done.
  void RunClients(const std::string& name,
                  const std::vector<std::vector<v1::RefineRequest>>& per_client) {
    std::atomic<int> writers_left{static_cast<int>(per_client.size())};
    std::vector<std::thread> threads;
    for (size_t t = 0; t < per_client.size(); ++t) {
      threads.emplace_back([&, t] {
        absl::StatusOr<MeshClient> c = server_.Client();
        if (!c.ok()) {
          std::lock_guard<std::mutex> l(mu_);
          errors_.push_back(c.status().ToString());
          --writers_left;
          return;
        }
        const std::vector<v1::RefineRequest>& mine = per_client[t];
        for (size_t i = 0; i < mine.size(); i += 5) {
          std::vector<v1::RefineRequest> batch(
              mine.begin() + i, mine.begin() + std::min(mine.size(), i + 5));
          absl::StatusOr<std::vector<v1::RefineResponse>> r = c->RefineAll(batch);
          std::lock_guard<std::mutex> l(mu_);
          if (!r.ok()) {
            errors_.push_back(r.status().ToString());
            break;
          }
          for (size_t j = 0; j < batch.size(); ++j) answers_.push_back({batch[j], (*r)[j]});
        }
        --writers_left;
      });
    }
    threads.emplace_back([&] {
      absl::StatusOr<MeshClient> c = server_.Client();
      if (!c.ok()) return;
      do {
        v1::ExtractRequest er;
        er.set_name(name);
        er.set_chunk_simplices(500);
        absl::StatusOr<client::ExtractedMesh> m = c->ExtractToMesh(er);
        std::lock_guard<std::mutex> l(mu_);
        if (!m.ok()) {
          errors_.push_back("Extract: " + m.status().ToString());
          break;
        }
        snapshots_[m->version] = SetOf(m->mesh);
      } while (writers_left > 0);
    });
    for (std::thread& t : threads) t.join();
  }

  // Checks the answers against a serial replay. apply(request) applies it
  // to the model and returns whether the model changed (an error if the
  // model rejects it); state() is the model's mesh; noop_ok(request)
  // whether the request changes nothing in the current model state;
  // fails_ok(request) whether the model rejects it in the current state.
  template <typename Apply, typename State, typename Noop, typename Fails>
  void CheckSerial(const std::string& name, uint64_t start_version, Apply apply, State state,
                   Noop noop_ok, Fails fails_ok) {
    for (const std::string& e : errors_) ADD_FAILURE() << e;
    ASSERT_OK_AND_ASSIGN(MeshClient c, server_.Client());
    ASSERT_OK_AND_ASSIGN(v1::Mesh final_mesh, c.GetMesh(name));
    const uint64_t last = final_mesh.version();
    // Answers by version; the effective ones (a non-empty change) must have
    // distinct versions, and the versions must run from start_version
    // without a gap.
    std::map<uint64_t, std::vector<const Answer*>> by_version;
    for (const Answer& a : answers_) {
      EXPECT_EQ(a.response.request_id(), a.request.request_id());
      EXPECT_GE(a.response.version(), start_version);
      EXPECT_LE(a.response.version(), last);
      by_version[a.response.version()].push_back(&a);
    }
    SimplexSet current = state();
    if (snapshots_.count(start_version)) {
      EXPECT_TRUE(snapshots_[start_version] == current) << "snapshot at " << start_version;
    }
    auto check_passive = [&](const Answer* a, uint64_t v) {
      const absl::Status st = client::RequestStatusToAbsl(a->response.status());
      if (st.ok()) {
        EXPECT_TRUE(noop_ok(a->request))
            << "request " << a->request.ShortDebugString() << " reported version " << v
            << " without a change, but it changes the state of version " << v;
      } else {
        EXPECT_TRUE(fails_ok(a->request))
            << "request " << a->request.ShortDebugString() << " failed (" << st
            << ") at version " << v << ", where it is valid";
      }
      EXPECT_EQ(WireCount(a->response.removed()) + WireCount(a->response.added()), 0u);
    };
    for (const Answer* a : by_version[start_version]) check_passive(a, start_version);
    size_t effective = 0;
    for (uint64_t v = start_version + 1; v <= last; ++v) {
      SCOPED_TRACE(absl::StrCat("version ", v));
      auto it = by_version.find(v);
      ASSERT_TRUE(it != by_version.end()) << "no acknowledged request committed version " << v;
      // The committing request: the OK one that changes something, or the
      // single (no-op) answer of a version bumped without a change.
      const Answer* commit = nullptr;
      for (const Answer* a : it->second) {
        if (!client::RequestStatusToAbsl(a->response.status()).ok()) continue;
        if (WireCount(a->response.removed()) + WireCount(a->response.added()) == 0) continue;
        EXPECT_EQ(commit, nullptr) << "two requests committed version " << v;
        commit = a;
      }
      if (commit == nullptr) {
        ASSERT_EQ(it->second.size(), 1u) << "version " << v << " has no committing request";
        commit = it->second[0];
        ASSERT_OK(client::RequestStatusToAbsl(commit->response.status()));
        EXPECT_TRUE(noop_ok(commit->request));
        continue;
      }
      ++effective;
      absl::StatusOr<bool> changed = apply(commit->request);
      ASSERT_TRUE(changed.ok()) << changed.status() << " for "
                                << commit->request.ShortDebugString();
      EXPECT_TRUE(*changed);
      SimplexSet next = state();
      ASSERT_OK(ApplyDelta(current, commit->response));
      EXPECT_TRUE(current == next) << "the change of version " << v
                                   << " differs from its serial replay";
      current = std::move(next);
      EXPECT_EQ(commit->response.counts().simplices(), current.size());
      for (const Answer* a : it->second) {
        if (a != commit) check_passive(a, v);
      }
      if (auto s = snapshots_.find(v); s != snapshots_.end()) {
        EXPECT_TRUE(s->second == current) << "Extract at version " << v
                                          << " is not the serial state";
      }
    }
    EXPECT_GT(effective, 0u);
    ASSERT_OK_AND_ASSIGN(client::ExtractedMesh got, c.ExtractToMesh([&] {
      v1::ExtractRequest er;
      er.set_name(name);
      return er;
    }()));
    EXPECT_EQ(got.version, last);
    EXPECT_OK(CheckConforming(got.mesh));
    EXPECT_OK(CheckVolume(got.mesh));
    EXPECT_TRUE(SetOf(got.mesh) == current) << "the final mesh is not the serial replay";
    for (const auto& [v, s] : snapshots_) {
      SimplexMesh m = MeshOfSet(got.mesh.dim, got.mesh.grid, s);
      const absl::Status st = CheckConforming(m);
      EXPECT_TRUE(st.ok()) << "Extract at version " << v << ": " << st;
    }
    std::cerr << answers_.size() << " answers, " << effective << " changes, "
              << snapshots_.size() << " concurrent extractions\n";
  }

  std::string dir_;
  ServerProcess server_{DIAMESHD};
  std::mutex mu_;
  std::vector<Answer> answers_;
  std::vector<std::string> errors_;
  std::map<uint64_t, SimplexSet> snapshots_;
};

TEST_F(ConcurrencyTest, DiamondRefinementsEqualASerialOrder) {
  const int d = 3, N = 5;
  const std::string name = "m";
  ASSERT_OK_AND_ASSIGN(MeshClient c, server_.Client());
  ASSERT_OK_AND_ASSIGN(v1::Mesh m,
                       c.CreateMesh(client::CreateMeshRequestOf(name, d, N, v1::MESH_KIND_DIAMONDS, v1::STORAGE_FORM_BOTH)));
  constexpr int kClients = 4, kEach = 60;
  std::vector<std::vector<v1::RefineRequest>> per_client(kClients);
  for (int t = 0; t < kClients; ++t) {
    std::mt19937_64 rng(100 + t);
    std::vector<Point> mine;
    for (int i = 0; i < kEach; ++i) {
      const uint64_t id = uint64_t(t) * 1000 + i + 1;
      // Mostly refinements of random centres (coarser ones first, so that
      // the clients overlap), some coarsenings of earlier ones that may or
      // may not still be possible when they arrive.
      if (i % 6 == 5 && !mine.empty()) {
        per_client[t].push_back(DiamondRequest(name, d, mine[rng() % mine.size()], true, id));
      } else {
        const Point p = RandomRefinableCentre(d, N, rng, i < 20 ? 2 : i < 40 ? 1 : 0);
        mine.push_back(p);
        per_client[t].push_back(DiamondRequest(name, d, p, false, id));
      }
    }
  }
  RunClients(name, per_client);
  DiamondHierarchy h = *DiamondHierarchy::Create(d, N);
  auto centre = [&](const v1::DiamondRef& ref) {
    Point p{};
    for (int k = 0; k < d && k < ref.centre_size(); ++k) p[k] = ref.centre(k);
    return p;
  };
  CheckSerial(
      name, m.version(),
      [&](const v1::RefineRequest& r) -> absl::StatusOr<bool> {
        if (r.has_coarsen_diamond()) {
          absl::Status st = h.Coarsen(centre(r.coarsen_diamond()));
          if (!st.ok()) return st;
          return true;
        }
        absl::StatusOr<std::vector<Point>> chain = h.Refine(centre(r.refine_diamond()));
        if (!chain.ok()) return chain.status();
        return !chain->empty();
      },
      [&] { return ExpectedDiamonds(h); },
      [&](const v1::RefineRequest& r) {
        return r.has_refine_diamond() && h.IsRefined(centre(r.refine_diamond()));
      },
      [&](const v1::RefineRequest& r) {
        if (!r.has_coarsen_diamond()) return false;
        DiamondHierarchy copy = h;
        return !copy.Coarsen(centre(r.coarsen_diamond())).ok();
      });
  ASSERT_OK_AND_ASSIGN(v1::Mesh now, c.GetMesh(name));
  EXPECT_EQ(now.counts().refined_diamonds(), h.num_refined());
}

TEST_F(ConcurrencyTest, CubeRefinementsEqualASerialOrder) {
  const int d = 3, N = 6;
  const std::string name = "m";
  ASSERT_OK_AND_ASSIGN(MeshClient c, server_.Client());
  ASSERT_OK_AND_ASSIGN(v1::Mesh m,
                       c.CreateMesh(client::CreateMeshRequestOf(name, d, N, v1::MESH_KIND_CUBES, v1::STORAGE_FORM_BOTH)));
  constexpr int kClients = 4, kEach = 25;
  std::vector<std::vector<v1::RefineRequest>> per_client(kClients);
  for (int t = 0; t < kClients; ++t) {
    std::mt19937_64 rng(200 + t);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < kEach; ++i) {
      std::vector<double> x(d);
      for (double& v : x) v = u(rng);
      const int level = 1 + static_cast<int>(rng() % N);
      per_client[t].push_back(PointRequest(name, x, level, uint64_t(t) * 1000 + i + 1));
    }
  }
  RunClients(name, per_client);
  CubeModel model(d, N);
  auto point = [&](const v1::RefinePoint& p) {
    return std::vector<double>(p.point().begin(), p.point().end());
  };
  CheckSerial(
      name, m.version(),
      [&](const v1::RefineRequest& r) -> absl::StatusOr<bool> {
        const size_t before = model.cubes().cubes.size();
        model.RefinePoint(point(r.refine_point()), r.refine_point().level());
        return model.cubes().cubes.size() != before;
      },
      [&] { return model.Expected(); },
      [&](const v1::RefineRequest& r) {
        return model.LevelAt(point(r.refine_point())) >= r.refine_point().level();
      },
      [&](const v1::RefineRequest&) { return false; });
  ASSERT_OK_AND_ASSIGN(v1::Mesh now, c.GetMesh(name));
  EXPECT_EQ(now.counts().cubes(), model.cubes().cubes.size());
}

}  // namespace
}  // namespace diamesh::testing
