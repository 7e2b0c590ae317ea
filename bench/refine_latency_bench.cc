// Latency of single refine_point and refine_diamond requests on big meshes
// (issue 19, goal 4), warm and cold, with --sync on, and the server's RSS
// per tetrahedron, in one run.
//
//   refine_latency_bench [--quick] [--max-size S] [--refines K] [--rounds R]
//                        [--warmup W] [--seed X] [--no-sync] [--server-log]
//                        [--keep]
//
// It starts the diameshd next to itself on a free 127.0.0.1 port with a
// fresh data directory (--sync=true, the default; --quiet; --max-cells
// raised to 10^9 so that the largest mesh fits) and:
//   1. creates three 3D CUBES meshes (storage DIAMOND, max_level L+1 so
//      that every leaf can split) by UploadCubes of sphere octrees:
//      refined to level L around a sphere of radius r about the centre,
//      (L, r) = (7, 0.325), (9, 0.255), (10, 0.4) for about 10^6, 10^7
//      and 10^8 tetrahedra: 1,011,168, 10,085,376 and 99,013,392 (--quick:
//      levels 4, 5, 6 at r = 0.375, 18,192 to 330,816; --max-size
//      S leaves out the sizes whose target is above S, e.g. 1e7). It prints
//      each mesh's exact counts, and the server's VmRSS and VmHWM around
//      each upload (VmHWM reset first), as bytes per tetrahedron;
//   2. warm: per mesh and operation W (default 5) untimed requests; then,
//      once diameshd is idle (below 5% of a CPU over 1 s: the first write
//      after an upload makes RocksDB flush and compact the upload's
//      memtables, seconds of work after the 10^8 one), K
//      (default 300) timed ones, in R (default 30) rounds over all meshes
//      and operations (a burst of other load on the machine, or a slow
//      spell of the disk's syncs, then slows a round of every size, not
//      all requests of one);
//   3. cold, once per operation: diameshd stopped (SIGTERM) and restarted
//      on the same data; it opens a mesh on its first request, so the
//      first request on each mesh (smallest first) is timed and reported
//      apart, as "cold first request", with the server's VmRSS growth and
//      peak over the open, per tetrahedron; in the first of them, a
//      ListMeshes and a GetMesh of that mesh, each sent from its own thread
//      100 ms into the request, are timed too; then K more per mesh, in R
//      rounds;
//   4. the goals, as PASS/FAIL lines: warm p99 <= 10 ms at 10^8
//      tetrahedra, and max/min of the warm p50 over the sizes <= 1.5, per
//      operation.
// After each round of each phase, 5 appends of 512 bytes to a file in
// the data directory's file system, each followed by fdatasync, are timed:
// the file system's sync time at that moment, for comparison (a file of
// this process: not RocksDB's log, whose syncs may cost otherwise). Per
// phase it prints their quantiles, and per round their median next to the
// median of the round's requests.
// --no-sync runs diameshd --sync=false instead, to see the latency without
// the disk's syncs; the goals are for --sync=true. --server-log: diameshd
// without --quiet, a line per request in its log (with --keep, to read).
// Each request is one in flight on one Refine stream; latency = Send to
// Read. Targets (fixed seed): distinct random leaves of the balanced mesh
// (the client balances the uploaded cubes as the server does), different
// ones for every request. refine_diamond names the leaf's centre (a cube
// centre, the only diamonds a CUBES mesh accepts); refine_point a random
// point inside the leaf with level = the leaf's level + 1. Either splits
// the leaf, and whatever the edge balance forces. A request that changed
// nothing (its leaf was split meanwhile by an earlier request's balancing)
// is counted and left out.
// "Cold" is the server process's: the data directory was just written, so
// the operating system's page cache may hold its files.
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "bench/bench_util.h"
#include "bench/service_util.h"
#include "client/mesh_client.h"
#include "core/cubes/balance.h"
#include "core/cubes/cube_mesh_generators.h"
#include "core/grid/cube_mesh.h"
#include DIAMESH_BENCH_USAGE  // kUsage: this file's header comment

using namespace diamesh;
using bench::Clock;
using bench::Die;
using bench::Must;
using bench::Quantile;
using bench::SecondsSince;
namespace v1 = diamesh::v1;

namespace {

constexpr int kDim = 3;
constexpr std::chrono::milliseconds kProbeDelay(100);
constexpr int kOps = 2;  // refine_point, refine_diamond
const char* const kOpName[kOps] = {"refine_point", "refine_diamond"};

struct SizeSpec {
  double target;  // tetrahedra, about
  int level;      // of the sphere octree
  double radius;
};

// The sizes in increasing order.
std::vector<SizeSpec> Sizes(bool quick, double max_size) {
  std::vector<SizeSpec> all = quick ? std::vector<SizeSpec>{{2e4, 4, 0.375}, {8e4, 5, 0.375},
                                                            {3e5, 6, 0.375}}
                                    : std::vector<SizeSpec>{{1e6, 7, 0.325}, {1e7, 9, 0.255},
                                                            {1e8, 10, 0.4}};
  std::vector<SizeSpec> out;
  for (const SizeSpec& s : all) {
    if (s.target <= max_size * 1.0001) out.push_back(s);
  }
  return out;
}

std::string LoadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return absl::StrCat(a, " ", b, " ", c);
}

std::string Mb(long long bytes) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f MB", bytes / 1e6);
  return b;
}

// Bytes per tetrahedron, "-" when unknown.
std::string PerTet(long long bytes, uint64_t tets) {
  if (bytes < 0 || tets == 0) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.1f B/tet", static_cast<double>(bytes) / tets);
  return b;
}

struct MeshCase {
  SizeSpec spec;
  std::string name;
  int max_level = 0;
  uint64_t uploaded = 0, cubes = 0, tets = 0, diamonds = 0;
  // Distinct leaves of the balanced mesh, in random order, per operation;
  // each request takes the next one.
  std::vector<Cube> targets[kOps];
  size_t next[kOps] = {0, 0};
  // Latencies per phase (0 warm, 1 cold) and operation.
  bench::RefineRound rounds[2][kOps];
  double cold_first_ms[kOps] = {0, 0};
  bool cold_first_changed[kOps] = {false, false};
  // Server memory: around the upload, and around the open on the first
  // cold request (per operation's restart).
  long long rss_before_upload = -1, rss_after_upload = -1, hwm_upload = -1;
  long long rss_before_open[kOps] = {-1, -1}, rss_after_open[kOps] = {-1, -1},
            hwm_open[kOps] = {-1, -1};
};

v1::RefineRequest NextRequest(MeshCase& m, int op, std::mt19937_64& rng) {
  if (m.next[op] >= m.targets[op].size()) Die("ran out of targets for " + m.name);
  const Cube c = m.targets[op][m.next[op]++];
  if (op == 1) {
    Point centre{};  // on the vertex grid max_level + 1
    for (int k = 0; k < kDim; ++k) centre[k] = (2 * c.pos[k] + 1) << (m.max_level - c.level);
    return bench::RefineDiamondRequest(m.name, kDim, centre);
  }
  v1::RefineRequest req;
  req.set_name(m.name);
  std::uniform_real_distribution<double> inside(0.1, 0.9);
  const double side = std::ldexp(1.0, -c.level);
  for (int k = 0; k < kDim; ++k) {
    req.mutable_refine_point()->add_point((c.pos[k] + inside(rng)) * side);
  }
  req.mutable_refine_point()->set_level(c.level + 1);
  return req;
}

// Picks `per_op` distinct leaves per operation (none shared) among the
// balanced mesh's leaves below max_level.
void PickTargets(MeshCase& m, const CubeMesh& balanced, size_t per_op, std::mt19937_64& rng) {
  std::vector<size_t> eligible;
  for (size_t i = 0; i < balanced.cubes.size(); ++i) {
    if (balanced.cubes[i].level < m.max_level) eligible.push_back(i);
  }
  if (eligible.size() < kOps * per_op) {
    Die(absl::StrCat(m.name, ": ", eligible.size(), " leaves can split, fewer than the ",
                     kOps * per_op, " requests asked"));
  }
  // A partial Fisher-Yates shuffle: the first kOps * per_op.
  for (size_t i = 0; i < kOps * per_op; ++i) {
    std::uniform_int_distribution<size_t> pick(i, eligible.size() - 1);
    std::swap(eligible[i], eligible[pick(rng)]);
    m.targets[i % kOps].push_back(balanced.cubes[eligible[i]]);
  }
}

// The file system's share of a synced write, for comparison: n appends of
// 512 bytes to a file in dir, each followed by fdatasync (a RocksDB write
// with sync = true appends to its log and syncs it), in ms each.
void TimeFsyncs(const std::string& dir, int n, std::vector<double>& out) {
  const std::string path = dir + "/fsync_probe";
  const int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  if (fd < 0) Die("cannot open " + path);
  char buf[512];
  std::memset(buf, 'x', sizeof buf);
  for (int i = 0; i < n; ++i) {
    const auto t0 = Clock::now();
    if (write(fd, buf, sizeof buf) != static_cast<ssize_t>(sizeof buf) || fdatasync(fd) != 0) {
      Die("write + fdatasync of " + path + " failed");
    }
    out.push_back(SecondsSince(t0) * 1e3);
  }
  close(fd);
  std::filesystem::remove(path);
}

// A phase's fdatasync times (TimeFsyncs), and per round the median of
// those and of the round's Refine latencies (all meshes and operations).
struct PhaseTimes {
  std::vector<double> fsyncs;
  std::vector<double> round_fsync_p50, round_refine_p50;
};

// K requests of each operation in `ops` per mesh, in `rounds` rounds over
// all meshes and operations, into phase's latencies; after each round,
// kFsyncsPerRound fsyncs (TimeFsyncs) in dir.
constexpr int kFsyncsPerRound = 5;
void TimeInRounds(std::vector<MeshCase>& meshes, const std::vector<int>& ops, int phase, int k,
                  int rounds, bench::RefineTimer& timer, std::mt19937_64& rng,
                  const std::string& dir, PhaseTimes& times) {
  for (int r = 0; r < rounds; ++r) {
    const int n = k * (r + 1) / rounds - k * r / rounds;
    std::vector<double> refines, fsyncs;
    for (MeshCase& m : meshes) {
      for (int op : ops) {
        for (int i = 0; i < n; ++i) {
          bool changed = false;
          const double ms = timer.Time(NextRequest(m, op, rng), &changed);
          m.rounds[phase][op].Add(ms, changed);
          if (changed) refines.push_back(ms);
        }
      }
    }
    TimeFsyncs(dir, kFsyncsPerRound, fsyncs);
    times.fsyncs.insert(times.fsyncs.end(), fsyncs.begin(), fsyncs.end());
    times.round_fsync_p50.push_back(Quantile(fsyncs, 0.5));
    times.round_refine_p50.push_back(Quantile(refines, 0.5));
  }
}

void PrintPhaseTimes(const PhaseTimes& t) {
  const std::vector<double>& ms = t.fsyncs;
  std::printf("  for comparison, 512-byte append + fdatasync in the data directory's file "
              "system, between the rounds: p50 %.3f ms, p99 %.3f ms, max %.3f ms (%zu)\n",
              Quantile(ms, 0.5), Quantile(ms, 0.99), bench::Max(ms), ms.size());
  for (int which = 0; which < 2; ++which) {
    std::printf("  per round, p50 ms of %s:", which ? "the requests" : "fdatasync   ");
    for (double v : which ? t.round_refine_p50 : t.round_fsync_p50) std::printf(" %.1f", v);
    std::printf("\n");
  }
}

void PrintRound(const char* label, const bench::RefineRound& r) {
  std::printf("    %-15s p50 %7.3f ms  p99 %7.3f ms  max %8.3f ms  (%zu requests, %" PRIu64
              " no-ops left out)\n",
              label, Quantile(r.ms, 0.5), Quantile(r.ms, 0.99), bench::Max(r.ms), r.ms.size(),
              r.noops);
}

double FlagDouble(int argc, char** argv, const char* name, double fallback) {
  for (int i = 1; i < argc; ++i) {
    if (std::string_view(argv[i]) != name) continue;
    char* end = nullptr;
    const double v = i + 1 < argc ? std::strtod(argv[i + 1], &end) : 0;
    if (i + 1 >= argc || end == argv[i + 1] || *end != '\0' || !(v > 0)) {
      Die(absl::StrCat(name, " takes a positive number (e.g. 1e7)"));
    }
    return v;
  }
  return fallback;
}

}  // namespace

int main(int argc, char** argv) {
  diamesh::bench::ExitOnHelp(argc, argv, kUsage);
  const bool quick = bench::HasFlag(argc, argv, "--quick");
  const bool keep = bench::HasFlag(argc, argv, "--keep");
  const double max_size = FlagDouble(argc, argv, "--max-size", 1e8);
  const int K = bench::IntFlag(argc, argv, "--refines", quick ? 20 : 300, 1, 1000000);
  const int rounds = std::min(K, bench::IntFlag(argc, argv, "--rounds", quick ? 2 : 30, 1, 1000));
  const int warmup = bench::IntFlag(argc, argv, "--warmup", 5, 0, 1000);
  const int seed = bench::IntFlag(argc, argv, "--seed", 20240519, 0, INT32_MAX);
  const std::vector<SizeSpec> sizes = Sizes(quick, max_size);
  if (sizes.empty()) Die("--max-size leaves no mesh");

  const std::string base = testing::MakeTempDir("refine_latency_bench");
  if (base.empty()) Die("mkdtemp failed");
  const std::string data = base + "/data", log = base + "/diameshd.log";
  const bool sync = !bench::HasFlag(argc, argv, "--no-sync");
  const char* sync_flag = sync ? "--sync=true" : "--sync=false";
  // --server-log: diameshd logs every RPC and Refine request (its time
  // and delta), to find what a slow request did; kept with --keep.
  const bool server_log = bench::HasFlag(argc, argv, "--server-log");
  std::vector<std::string> flags = {sync_flag, "--max-cells=1000000000"};
  if (!server_log) flags.push_back("--quiet");
  std::printf("refine_latency_bench: data in %s, server log %s; diameshd %s%s "
              "--max-cells=1000000000; load average %s\n",
              data.c_str(), log.c_str(), sync_flag, server_log ? "" : " --quiet",
              LoadAverage().c_str());
  std::printf("  %d timed requests per mesh, operation and phase, one in flight, in %d rounds; "
              "%d untimed first (warm); seed %d\n",
              K, rounds, warmup, seed);

  std::unique_ptr<bench::Server> server = bench::StartServer(data, log, flags);
  client::MeshClient c = bench::Connect(*server, std::chrono::minutes(60));
  std::mt19937_64 rng(static_cast<uint64_t>(seed));

  // 1. The meshes.
  std::printf("\nMeshes (3D CUBES, storage DIAMOND, sphere octrees uploaded as cubes; server RSS "
              "at the start %s):\n",
              Mb(bench::ProcessStatusBytes(server->pid(), "VmRSS")).c_str());
  const size_t per_op = static_cast<size_t>(warmup + 2 * K + 1);
  std::vector<MeshCase> meshes;
  uint64_t total_tets = 0;
  for (const SizeSpec& s : sizes) {
    MeshCase m;
    m.spec = s;
    m.name = absl::StrCat("sphere_l", s.level);
    m.max_level = s.level + 1;
    const auto t0 = Clock::now();
    CubeMesh cubes = Must(RefineWhile(kDim, s.level, [r = s.radius](const Cube& q) {
                            return CubeMeetsSphere(kDim, q, r);
                          }),
                          "RefineWhile");
    m.uploaded = cubes.cubes.size();
    {
      const CubeMesh balanced = Balance(cubes, Connectivity::kEdge);
      PickTargets(m, balanced, per_op, rng);
    }
    const double client_s = SecondsSince(t0);
    Must(c.CreateMesh(client::CreateMeshRequestOf(m.name, kDim, m.max_level, v1::MESH_KIND_CUBES,
                                                  v1::STORAGE_FORM_DIAMOND)),
         "CreateMesh " + m.name);
    const pid_t pid = server->pid();
    const bool reset = bench::ResetProcessPeakRss(pid);
    m.rss_before_upload = bench::ProcessStatusBytes(pid, "VmRSS");
    const auto t1 = Clock::now();
    Must(c.UploadCubes(m.name, cubes), "UploadCubes " + m.name);
    const double upload_s = SecondsSince(t1);
    cubes = CubeMesh();
    m.rss_after_upload = bench::ProcessStatusBytes(pid, "VmRSS");
    m.hwm_upload = reset ? bench::ProcessStatusBytes(pid, "VmHWM") : -1;
    const v1::Mesh got = Must(c.GetMesh(m.name), "GetMesh " + m.name);
    m.cubes = got.counts().cubes();
    m.tets = got.counts().simplices();
    m.diamonds = got.counts().diamonds();
    total_tets += m.tets;
    std::printf("  %s: level %d, radius %.3f, max_level %d: %" PRIu64 " cubes uploaded, %" PRIu64
                " after balancing, %" PRIu64 " tetrahedra, %" PRIu64 " diamonds\n",
                m.name.c_str(), s.level, s.radius, m.max_level, m.uploaded, m.cubes, m.tets,
                m.diamonds);
    std::printf("    client generate + balance + targets %.1f s; UploadCubes (server: balance, "
                "triangulate, encode, commit) %.1f s\n",
                client_s, upload_s);
    std::printf("    server VmRSS %s -> %s: +%s for this mesh; peak during the upload %s "
                "above the start (%s); all meshes so far %s (%s)\n",
                Mb(m.rss_before_upload).c_str(), Mb(m.rss_after_upload).c_str(),
                PerTet(m.rss_after_upload - m.rss_before_upload, m.tets).c_str(),
                reset ? Mb(m.hwm_upload - m.rss_before_upload).c_str() : "unknown",
                reset ? PerTet(m.hwm_upload - m.rss_before_upload, m.tets).c_str() : "-",
                Mb(m.rss_after_upload).c_str(), PerTet(m.rss_after_upload, total_tets).c_str());
    std::fflush(stdout);
    meshes.push_back(std::move(m));
  }

  // fdatasync times per phase: warm, cold refine_point, cold refine_diamond.
  PhaseTimes phase_times[1 + kOps];

  // 2. Warm.
  double idle_s = 0;
  {
    bench::RefineTimer timer(c);
    bench::RefineRound ignored;
    for (MeshCase& m : meshes) {
      for (int op = 0; op < kOps; ++op) {
        for (int i = 0; i < warmup; ++i) timer.TimeInto(NextRequest(m, op, rng), ignored);
      }
    }
    // The uploads' memtables (one batch each, past RocksDB's write buffer)
    // are flushed when the first write after them arrives, and compacted
    // then: seconds of background CPU after the 10^8 one.
    idle_s = bench::WaitServerIdle(*server);
    TimeInRounds(meshes, {0, 1}, 0, K, rounds, timer, rng, base, phase_times[0]);
  }
  std::printf("\nWarm (the server that built the meshes, after %d untimed requests per mesh and "
              "operation, then %.1f s until diameshd used < 5%% of a CPU over 1 s):\n",
              warmup, idle_s);
  for (MeshCase& m : meshes) {
    std::printf("  %s (%" PRIu64 " tetrahedra):\n", m.name.c_str(), m.tets);
    for (int op = 0; op < kOps; ++op) PrintRound(kOpName[op], m.rounds[0][op]);
  }
  PrintPhaseTimes(phase_times[0]);
  std::fflush(stdout);

  // 3. Cold, once per operation.
  for (int op = 0; op < kOps; ++op) {
    const double stop_s = bench::StopServer(*server);
    const auto t0 = Clock::now();
    server = bench::StartServer(data, log, flags);
    const double start_s = SecondsSince(t0);
    c = bench::Connect(*server, std::chrono::minutes(60));
    const pid_t pid = server->pid();
    std::printf("\nCold, %s: diameshd stopped (SIGTERM, %.1f s) and restarted on the same data: "
                "health SERVING after %.2f s (polled, about 1 s resolution), VmRSS %s\n",
                kOpName[op], stop_s, start_s,
                Mb(bench::ProcessStatusBytes(pid, "VmRSS")).c_str());
    bench::RefineTimer timer(c);
    for (MeshCase& m : meshes) {
      const bool reset = bench::ResetProcessPeakRss(pid);
      m.rss_before_open[op] = bench::ProcessStatusBytes(pid, "VmRSS");
      // In the first cold phase: a ListMeshes and a GetMesh of this mesh,
      // each from its own thread, sent kProbeDelay into the first request.
      double list_ms = -1, get_ms = -1;
      std::vector<std::thread> probes;
      if (op == 0) {
        probes.emplace_back([&] {
          std::this_thread::sleep_for(kProbeDelay);
          const auto t = Clock::now();
          Must(c.ListMeshes(), "ListMeshes");
          list_ms = SecondsSince(t) * 1e3;
        });
        probes.emplace_back([&] {
          std::this_thread::sleep_for(kProbeDelay);
          const auto t = Clock::now();
          Must(c.GetMesh(m.name), "GetMesh");
          get_ms = SecondsSince(t) * 1e3;
        });
      }
      m.cold_first_ms[op] = timer.Time(NextRequest(m, op, rng), &m.cold_first_changed[op]);
      for (std::thread& t : probes) t.join();
      m.rss_after_open[op] = bench::ProcessStatusBytes(pid, "VmRSS");
      m.hwm_open[op] = reset ? bench::ProcessStatusBytes(pid, "VmHWM") : -1;
      std::printf("  %s (%" PRIu64 " tetrahedra): cold first request %.1f ms%s; VmRSS +%s (%s), "
                  "peak during it +%s (%s)\n",
                  m.name.c_str(), m.tets, m.cold_first_ms[op],
                  m.cold_first_changed[op] ? "" : " (a no-op)",
                  Mb(m.rss_after_open[op] - m.rss_before_open[op]).c_str(),
                  PerTet(m.rss_after_open[op] - m.rss_before_open[op], m.tets).c_str(),
                  reset ? Mb(m.hwm_open[op] - m.rss_before_open[op]).c_str() : "unknown",
                  reset ? PerTet(m.hwm_open[op] - m.rss_before_open[op], m.tets).c_str() : "-");
      if (op == 0) {
        std::printf("    sent %lld ms into that request: ListMeshes answered in %.1f ms, GetMesh "
                    "of this mesh in %.1f ms\n",
                    static_cast<long long>(kProbeDelay.count()), list_ms, get_ms);
      }
      std::fflush(stdout);
    }
    TimeInRounds(meshes, {op}, 1, K, rounds, timer, rng, base, phase_times[1 + op]);
    std::printf("  the next %d requests per mesh:\n", K);
    for (MeshCase& m : meshes) {
      char label[64];
      std::snprintf(label, sizeof label, "%s", m.name.c_str());
      PrintRound(label, m.rounds[1][op]);
    }
    PrintPhaseTimes(phase_times[1 + op]);
    std::printf("  server VmRSS with every mesh open: %s (%s over all %" PRIu64
                " tetrahedra), VmHWM %s\n",
                Mb(bench::ProcessStatusBytes(pid, "VmRSS")).c_str(),
                PerTet(bench::ProcessStatusBytes(pid, "VmRSS"), total_tets).c_str(), total_tets,
                Mb(bench::ProcessStatusBytes(pid, "VmHWM")).c_str());
  }

  // 4. Summary and goals.
  std::printf("\nSummary (3D CUBES meshes, %s, one request in flight; load average "
              "%s)\n", sync_flag, LoadAverage().c_str());
  std::printf("  %-11s %11s  %-14s | %-26s | %-10s %-26s\n", "mesh", "tetrahedra", "operation",
              "warm p50 / p99 / max ms", "cold first", "cold next p50 / p99 ms");
  for (const MeshCase& m : meshes) {
    for (int op = 0; op < kOps; ++op) {
      const std::vector<double>& w = m.rounds[0][op].ms;
      const std::vector<double>& cn = m.rounds[1][op].ms;
      std::printf("  %-11s %11" PRIu64 "  %-14s | %7.3f / %7.3f / %8.3f | %8.1f ms %7.3f / %7.3f\n",
                  m.name.c_str(), m.tets, kOpName[op], Quantile(w, 0.5), Quantile(w, 0.99),
                  bench::Max(w), m.cold_first_ms[op], Quantile(cn, 0.5), Quantile(cn, 0.99));
    }
  }
  std::printf("  server memory per tetrahedron (VmRSS growth; peak = VmHWM above the start):\n");
  for (const MeshCase& m : meshes) {
    std::printf("    %-11s %11" PRIu64 " tets: after the upload %s (peak %s); opened after a "
                "restart %s / %s (peak %s / %s)\n",
                m.name.c_str(), m.tets,
                PerTet(m.rss_after_upload - m.rss_before_upload, m.tets).c_str(),
                PerTet(m.hwm_upload < 0 ? -1 : m.hwm_upload - m.rss_before_upload, m.tets).c_str(),
                PerTet(m.rss_after_open[0] - m.rss_before_open[0], m.tets).c_str(),
                PerTet(m.rss_after_open[1] - m.rss_before_open[1], m.tets).c_str(),
                PerTet(m.hwm_open[0] < 0 ? -1 : m.hwm_open[0] - m.rss_before_open[0], m.tets).c_str(),
                PerTet(m.hwm_open[1] < 0 ? -1 : m.hwm_open[1] - m.rss_before_open[1], m.tets).c_str());
  }
  const MeshCase& largest = meshes.back();
  const bool full = !quick && meshes.size() == 3;
  if (!sync) {
    std::printf("  (--no-sync: the goal lines below compare only; the goals are for "
                "--sync=true)\n");
  }
  const bool at_1e8 = largest.tets >= 50'000'000;
  for (int op = 0; op < kOps; ++op) {
    const double p99 = Quantile(largest.rounds[0][op].ms, 0.99);
    if (at_1e8) {
      std::printf("  goal: warm p99 at 10^8 tetrahedra <= 10 ms: %-14s %.3f ms on %" PRIu64
                  " tetrahedra: %s\n",
                  kOpName[op], p99, largest.tets, bench::PassFail(p99 <= 10));
    } else {
      std::printf("  goal: warm p99 at 10^8 tetrahedra <= 10 ms: %-14s SKIPPED (the largest "
                  "mesh of this run has %" PRIu64 " tetrahedra; its p99 %.3f ms)\n",
                  kOpName[op], largest.tets, p99);
    }
  }
  for (int op = 0; op < kOps; ++op) {
    double lo = 1e300, hi = 0;
    std::string each;
    for (const MeshCase& m : meshes) {
      const double p50 = Quantile(m.rounds[0][op].ms, 0.5);
      lo = std::min(lo, p50);
      hi = std::max(hi, p50);
      char b[32];
      std::snprintf(b, sizeof b, "%s%.3f", each.empty() ? "" : ", ", p50);
      each += b;
    }
    const double ratio = lo > 0 ? hi / lo : 0;
    std::printf("  goal: warm p50 max/min over the %zu sizes <= 1.5: %-14s %.2f (p50 %s ms): %s%s\n",
                meshes.size(), kOpName[op], ratio, each.c_str(), bench::PassFail(ratio <= 1.5),
                full ? "" : " (this run's sizes; the goal's are 10^6, 10^7 and 10^8)");
  }
  bench::StopServer(*server);
  server.reset();
  if (!keep) std::filesystem::remove_all(base);
  return 0;
}
