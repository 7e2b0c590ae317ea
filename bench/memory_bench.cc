// The server's memory with many big meshes stored, and its startup (issue
// 19, goals 1 and 2), in one run:
//
//   memory_bench [--quick] [--meshes M] [--cache-mib C] [--keep]
//
// It starts the diameshd next to itself on a free 127.0.0.1 port with a
// fresh data directory (--sync=false: this measures memory, not syncs;
// --quiet; --max-cells=10^9; --cache-bytes=C MiB, default 256) and:
//   1. uploads M (default 10) 3D CUBES meshes (storage DIAMOND, max_level
//      10), each the sphere octree of level 9 around a sphere of radius
//      0.255 (10,085,376 tetrahedra; --quick: M = 3, level 6, radius 0.375,
//      330,816), printing the server's VmRSS after each;
//   2. budget (C): stops diameshd (SIGTERM) and restarts it on the same
//      data with the same flags. It times the start until health answers
//      SERVING, and a ListMeshes and a GetMesh right after it (goal: 1 s
//      whatever is stored). Then, per mesh: an Extract of the box
//      [0.4, 0.6]^3 (the first request on the cold mesh: it opens it), then
//      one refine_point (its first change: it loads the structures, which
//      evicts others past the budget); each timed. Once diameshd is idle,
//      its VmRSS (goal: at most 3 B per stored tetrahedron plus C);
//   3. baseline, the same run: restarted with --cache-bytes=1 TiB, so that
//      nothing is evicted (every mesh held, as a server without a budget
//      holds them), the same requests on fresh points; its VmRSS per
//      stored tetrahedron, and the ratio of the two.
// VmRSS counts RocksDB's block cache (a quarter of --cache-bytes) and
// memtables too. The data directory is removed at the end (--keep keeps it).
#include <unistd.h>

#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "bench/bench_util.h"
#include "bench/service_util.h"
#include "client/mesh_client.h"
#include "core/cubes/cube_mesh_generators.h"
#include "core/grid/cube_mesh.h"
#include DIAMESH_BENCH_USAGE  // kUsage: this file's header comment

using namespace diamesh;
using bench::Clock;
using bench::Die;
using bench::Must;
using bench::SecondsSince;
namespace v1 = diamesh::v1;

namespace {

constexpr int kDim = 3;

std::string Mib(long long bytes) { return absl::StrCat(bytes >> 20, " MiB"); }

struct PhaseFigures {
  double start_s = 0, list_ms = 0, get_ms = 0;
  std::vector<double> extract_ms, refine_ms;
  long long rss = 0;
};

// Restarts diameshd with flags, times the start, List and Get, then the
// requests on every mesh, and reads the steady VmRSS.
PhaseFigures RunPhase(std::unique_ptr<bench::Server>& server, const std::string& data,
                      const std::string& log, const std::vector<std::string>& flags,
                      const std::vector<std::string>& names, int max_level, std::mt19937_64& rng) {
  PhaseFigures f;
  if (server) bench::StopServer(*server);
  const auto t0 = Clock::now();
  server = bench::StartServer(data, log, flags);  // returns once health is SERVING
  f.start_s = SecondsSince(t0);
  client::MeshClient c = bench::Connect(*server, std::chrono::minutes(30));
  auto t1 = Clock::now();
  const std::vector<v1::Mesh> listed = Must(c.ListMeshes(), "ListMeshes");
  f.list_ms = SecondsSince(t1) * 1e3;
  if (listed.size() != names.size()) Die("ListMeshes lists " + std::to_string(listed.size()));
  t1 = Clock::now();
  Must(c.GetMesh(names.back()), "GetMesh");
  f.get_ms = SecondsSince(t1) * 1e3;
  std::uniform_real_distribution<double> u(0.05, 0.95);
  for (const std::string& name : names) {
    v1::ExtractRequest er;
    er.set_name(name);
    er.set_vertex_encoding(v1::VERTEX_ENCODING_PACKED);
    for (int k = 0; k < kDim; ++k) {
      er.mutable_box()->add_lo(0.4);
      er.mutable_box()->add_hi(0.6);
    }
    uint64_t got = 0;
    t1 = Clock::now();
    Must(c.Extract(er,
                   [&](const v1::ExtractResponse& r) {
                     got += r.simplices().packed_vertices_size() / (kDim + 1);
                     return absl::OkStatus();
                   }),
         "Extract " + name);
    f.extract_ms.push_back(SecondsSince(t1) * 1e3);
    if (got == 0) Die("the box held no simplex of " + name);
    v1::RefineRequest rr;
    rr.set_name(name);
    for (int k = 0; k < kDim; ++k) rr.mutable_refine_point()->add_point(u(rng));
    rr.mutable_refine_point()->set_level(max_level);
    t1 = Clock::now();
    const std::vector<v1::RefineResponse> out = Must(c.RefineAll({rr}), "Refine " + name);
    f.refine_ms.push_back(SecondsSince(t1) * 1e3);
    Must(client::RequestStatusToAbsl(out.at(0).status()), "Refine " + name);
  }
  bench::WaitServerIdle(*server);
  f.rss = bench::ProcessStatusBytes(server->pid(), "VmRSS");
  return f;
}

void PrintPhase(const char* what, const PhaseFigures& f, uint64_t stored) {
  std::printf("\n%s:\n", what);
  std::printf("  start until health answers SERVING %.2f s; then ListMeshes %.1f ms, GetMesh %.1f ms\n",
              f.start_s, f.list_ms, f.get_ms);
  std::printf("  per mesh, first request (Extract of [0.4,0.6]^3, opens the mesh) ms:");
  for (double ms : f.extract_ms) std::printf(" %.0f", ms);
  std::printf("\n  per mesh, first change (refine_point, loads the structures) ms:");
  for (double ms : f.refine_ms) std::printf(" %.0f", ms);
  std::printf("\n  steady VmRSS %s: %.2f B per stored tetrahedron\n", Mib(f.rss).c_str(),
              static_cast<double>(f.rss) / static_cast<double>(stored));
}

}  // namespace

int main(int argc, char** argv) {
  diamesh::bench::ExitOnHelp(argc, argv, kUsage);
  const bool quick = bench::HasFlag(argc, argv, "--quick");
  const bool keep = bench::HasFlag(argc, argv, "--keep");
  const int meshes = bench::IntFlag(argc, argv, "--meshes", quick ? 3 : 10, 1, 1000);
  const int cache_mib = bench::IntFlag(argc, argv, "--cache-mib", quick ? 16 : 256, 1, 1 << 20);
  const int level = quick ? 6 : 9;
  const double radius = quick ? 0.375 : 0.255;
  const long long cache = static_cast<long long>(cache_mib) << 20;

  const std::string base = testing::MakeTempDir("memory_bench");
  if (base.empty()) Die("mkdtemp failed");
  const std::string data = base + "/data", log = base + "/diameshd.log";
  const std::vector<std::string> common = {"--sync=false", "--quiet", "--max-cells=1000000000"};
  std::vector<std::string> budget_flags = common, baseline_flags = common;
  budget_flags.push_back(absl::StrCat("--cache-bytes=", cache));
  baseline_flags.push_back(absl::StrCat("--cache-bytes=", uint64_t{1} << 40));
  std::printf("memory_bench: %d 3D CUBES meshes (sphere octree level %d, radius %.3f, max_level %d, "
              "storage DIAMOND); data in %s\n",
              meshes, level, radius, level + 1, data.c_str());

  // 1. The meshes.
  std::unique_ptr<bench::Server> server = bench::StartServer(data, log, budget_flags);
  std::vector<std::string> names;
  uint64_t stored = 0;
  {
    client::MeshClient c = bench::Connect(*server, std::chrono::minutes(30));
    const CubeMesh cubes = Must(RefineWhile(kDim, level, [radius](const Cube& q) {
                                  return CubeMeetsSphere(kDim, q, radius);
                                }),
                                "RefineWhile");
    for (int i = 0; i < meshes; ++i) {
      names.push_back(absl::StrCat("m", i));
      Must(c.CreateMesh(client::CreateMeshRequestOf(names.back(), kDim, level + 1, v1::MESH_KIND_CUBES,
                                                    v1::STORAGE_FORM_DIAMOND)),
           "CreateMesh");
      const auto t0 = Clock::now();
      Must(c.UploadCubes(names.back(), cubes), "UploadCubes");
      const double s = SecondsSince(t0);
      const uint64_t tets = Must(c.GetMesh(names.back()), "GetMesh").counts().simplices();
      stored += tets;
      std::printf("  %s: %" PRIu64 " tetrahedra, uploaded in %.1f s; server VmRSS %s\n",
                  names.back().c_str(), tets, s,
                  Mib(bench::ProcessStatusBytes(server->pid(), "VmRSS")).c_str());
    }
  }
  std::printf("  stored: %" PRIu64 " tetrahedra in %d meshes\n", stored, meshes);

  std::mt19937_64 rng(20261220);
  const PhaseFigures budget = RunPhase(server, data, log, budget_flags, names, level + 1, rng);
  PrintPhase(absl::StrCat("Budget: --cache-bytes=", cache, " (", cache_mib, " MiB)").c_str(), budget,
             stored);
  const PhaseFigures baseline = RunPhase(server, data, log, baseline_flags, names, level + 1, rng);
  PrintPhase("Baseline: --cache-bytes=1 TiB (nothing evicted)", baseline, stored);
  bench::StopServer(*server);
  server.reset();

  const double allowed = 3.0 * static_cast<double>(stored) + static_cast<double>(cache);
  std::printf("\nsteady VmRSS with the budget / without: %.3f (%s / %s)\n",
              static_cast<double>(budget.rss) / static_cast<double>(baseline.rss),
              Mib(budget.rss).c_str(), Mib(baseline.rss).c_str());
  std::printf("%s: steady VmRSS %s <= 3 B x %" PRIu64 " stored tetrahedra + the %s cache = %s "
              "(%.2f B per stored tetrahedron, the cache included)\n",
              static_cast<double>(budget.rss) <= allowed ? "PASS" : "FAIL", Mib(budget.rss).c_str(),
              stored, Mib(cache).c_str(), Mib(static_cast<long long>(allowed)).c_str(),
              static_cast<double>(budget.rss) / static_cast<double>(stored));
  std::printf("%s: start until healthy %.2f s, ListMeshes %.1f ms, GetMesh %.1f ms with %" PRIu64
              " tetrahedra stored (goal <= 1 s each)\n",
              budget.start_s <= 1 && budget.list_ms <= 1000 && budget.get_ms <= 1000 ? "PASS" : "FAIL",
              budget.start_s, budget.list_ms, budget.get_ms, stored);
  if (!keep) std::filesystem::remove_all(base);
  return 0;
}
