// Client-side cost of MeshClient::ExtractToMesh per simplex, from 10^5 to
// 10^7 simplices, in one run: time and memory per simplex should not grow
// with the mesh (issue 17, part 6: per-message exact reserves made it
// quadratic).
//
//   extract_bench [--quick] [--reps R] [--max-level L]
//
// Starts the diameshd next to itself on a free loopback port (fresh data
// directory, --sync=false), uploads uniform 3D cube meshes of levels 5, 6
// and 7 (6 tetrahedra per cube, no edge being refined: 196,608, 1,572,864
// and 12,582,912 simplices; --quick: levels 2 to 4; --max-level sets the
// largest) and
// extracts each whole, R times (default 3) after one untimed run, as
// `diamesh extract` does: packed vertices, the simplex and vertex counts of
// GetMesh as the size hint. For each size it prints the best run's client
// CPU (this process, gRPC's threads included), wall time, and the peak RSS
// above the RSS before the call (VmHWM reset first), each per simplex; then
// the max/min ratio of each per-simplex figure across the sizes. Runs also
// without the hint (growth alone).
#include <malloc.h>

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "bench/bench_util.h"
#include "client/mesh_client.h"
#include "core/cubes/cube_mesh_generators.h"
#include "tests/server/server_process.h"
#include DIAMESH_BENCH_USAGE  // kUsage: this file's header comment

using namespace diamesh;
namespace v1 = diamesh::v1;

namespace {

[[noreturn]] void Die(const std::string& what) {
  std::fprintf(stderr, "extract_bench: %s\n", what.c_str());
  std::exit(2);
}


struct Figures {
  double cpu = std::numeric_limits<double>::infinity();
  double wall = std::numeric_limits<double>::infinity();
  double peak_bytes = std::numeric_limits<double>::infinity();
};

// The best of reps runs (after one untimed run) of ExtractToMesh.
Figures TimeExtractToMesh(const client::MeshClient& c, const std::string& name,
                          const client::ExtractSizeHint& hint, uint64_t expect, int reps) {
  v1::ExtractRequest req;
  req.set_name(name);
  req.set_vertex_encoding(v1::VERTEX_ENCODING_PACKED);
  Figures best;
  for (int r = -1; r < reps; ++r) {
    malloc_trim(0);  // the previous result's pages go back: a fresh peak
    const bool reset = bench::ResetPeakRss();
    const long long rss0 = bench::ProcStatusBytes("VmRSS");
    uint64_t got = 0;
    const bench::RunStats s = bench::Measure([&] {
      const client::ExtractedMesh m = bench::ValueOrDie(c.ExtractToMesh(req, {}, hint), "ExtractToMesh");
      got = m.mesh.num_simplices();
    });
    const long long hwm = bench::ProcStatusBytes("VmHWM");
    if (got != expect) Die(absl::StrCat(name, ": extracted ", got, " simplices of ", expect));
    if (r < 0) continue;
    best.cpu = std::min(best.cpu, s.user + s.sys);
    best.wall = std::min(best.wall, s.wall);
    if (reset && rss0 >= 0 && hwm >= 0) {
      best.peak_bytes = std::min(best.peak_bytes, static_cast<double>(hwm - rss0));
    }
  }
  return best;
}

struct Row {
  int level;
  uint64_t simplices, vertices;
  Figures hinted, unhinted;
};

void PrintRatios(const std::vector<Row>& rows, bool hinted) {
  double lo[3], hi[3];
  for (int k = 0; k < 3; ++k) {
    lo[k] = std::numeric_limits<double>::infinity();
    hi[k] = 0;
  }
  for (const Row& r : rows) {
    const Figures& f = hinted ? r.hinted : r.unhinted;
    const double n = static_cast<double>(r.simplices);
    const double v[3] = {f.cpu / n, f.wall / n, f.peak_bytes / n};
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], v[k]);
      hi[k] = std::max(hi[k], v[k]);
    }
  }
  std::printf("  %-22s max/min per simplex across sizes: client CPU %.2f, wall %.2f, "
              "peak RSS %.2f\n",
              hinted ? "with the GetMesh hint:" : "without a hint:", hi[0] / lo[0],
              hi[1] / lo[1], hi[2] / lo[2]);
}

}  // namespace

int main(int argc, char** argv) {
  diamesh::bench::ExitOnHelp(argc, argv, kUsage);
  const bool quick = bench::HasFlag(argc, argv, "--quick");
  const int reps = bench::IntFlag(argc, argv, "--reps", quick ? 1 : 3, 1, 100);
  const int top = bench::IntFlag(argc, argv, "--max-level", quick ? 4 : 7, 3, 8);
  const int d = 3;
  std::vector<int> levels;
  for (int l = std::min(top, quick ? 2 : 5); l <= top; ++l) levels.push_back(l);

  const std::string base = testing::MakeTempDir("extract_bench");
  if (base.empty()) Die("mkdtemp failed");
  const std::string binary =
      std::filesystem::read_symlink("/proc/self/exe").parent_path().string() + "/diameshd";
  if (!std::filesystem::exists(binary)) Die(binary + " not found (build the diameshd target)");
  testing::ServerProcess server(binary);
  server.set_serve_timeout(std::chrono::seconds(60));
  if (absl::Status st = server.Start(base + "/data", base + "/diameshd.log",
                                     {"--sync=false", "--quiet"});
      !st.ok()) {
    Die(absl::StrCat("start diameshd: ", st.ToString()));
  }
  client::ClientOptions o;
  o.deadline = std::chrono::minutes(10);
  o.stream_deadline = o.deadline;
  const client::MeshClient c = bench::ValueOrDie(client::MeshClient::Connect(server.address(), o), "connect");

  std::printf("extract_bench: ExtractToMesh of whole uniform 3D meshes (packed vertices), "
              "best of %d runs per size; CPU is this process's (gRPC threads included)\n",
              reps);
  std::vector<Row> rows;
  for (int level : levels) {
    const std::string name = absl::StrCat("uniform", level);
    bench::ValueOrDie(c.CreateMesh(client::CreateMeshRequestOf(name, d, level, v1::MESH_KIND_CUBES,
                                                             v1::STORAGE_FORM_DIAMOND)),
                      "CreateMesh " + name);
    {
      const CubeMesh cubes = bench::ValueOrDie(GenerateCubeMesh(d, GeneratorKind::kUniform, level), "generate");
      const auto t0 = bench::Clock::now();
      bench::ValueOrDie(c.UploadCubes(name, cubes), "UploadCubes " + name);
      std::printf("  %s: %zu cubes uploaded in %.1f s\n", name.c_str(), cubes.cubes.size(),
                  bench::SecondsSince(t0));
    }
    const v1::Mesh m = bench::ValueOrDie(c.GetMesh(name), "GetMesh " + name);
    Row r{level, m.counts().simplices(), m.counts().vertices(), {}, {}};
    r.hinted = TimeExtractToMesh(c, name, {r.simplices}, r.simplices, reps);
    r.unhinted = TimeExtractToMesh(c, name, {}, r.simplices, reps);
    rows.push_back(r);
    if (absl::Status st = c.DeleteMesh(name); !st.ok()) Die("DeleteMesh: " + st.ToString());
  }
  std::printf("\n  %5s %11s %10s | %-36s | %-36s\n", "level", "simplices", "vertices",
              "with hint: CPU ns, wall ns, peak B", "no hint: CPU ns, wall ns, peak B");
  for (const Row& r : rows) {
    const double n = static_cast<double>(r.simplices);
    std::printf("  %5d %11" PRIu64 " %10" PRIu64 " | %10.1f %10.1f %12.1f   | %10.1f %10.1f "
                "%12.1f\n",
                r.level, r.simplices, r.vertices, r.hinted.cpu / n * 1e9,
                r.hinted.wall / n * 1e9, r.hinted.peak_bytes / n, r.unhinted.cpu / n * 1e9,
                r.unhinted.wall / n * 1e9, r.unhinted.peak_bytes / n);
  }
  std::printf("  (per simplex: client CPU ns, wall ns, peak RSS bytes above the call's start)\n");
  PrintRatios(rows, true);
  PrintRatios(rows, false);
  server.Kill(SIGTERM);
  std::filesystem::remove_all(base);
  return 0;
}
