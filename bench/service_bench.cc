// diameshd end to end, on loopback: bytes on disk per storage form, Extract
// throughput from the diamond records and from the explicit store, and the
// latency of single-diamond refinements with --sync on and off. Ratios are
// of figures measured in the same run.
//
//   service_bench [--quick] [--level L] [--grid N] [--reps R]
//                 [--refines K] [--rounds R] [--encoding both|packed|coords]
//                 [--keep]
//
// It starts the diameshd next to itself (same directory) on a free
// 127.0.0.1 port with a fresh data directory, --quiet, and:
//   1. creates two 3D meshes with storage BOTH: "sphere", a CUBES mesh of
//      the sphere octree of level L (default 7, 1.34M tetrahedra; max_level
//      L+1 so that every leaf can split) uploaded as cubes, and "torus", a
//      DIAMONDS mesh of grid N (default 8) on the synthetic torus field,
//      refined to a relative error of 0.0007 (1.16M tetrahedra);
//   2. bytes on disk as Stats reports them (DIAMOND: the diamond pages,
//      plus the cubes of a CUBES mesh; EXPLICIT: the simplices), before and
//      after Stats' compact (memtables flushed, the mesh's ranges compacted:
//      what remains is compressed SST files, both forms with the same
//      RocksDB options);
//   3. Extract, whole mesh, default chunks (65536 simplices), for each
//      vertex encoding (packed_vertices, what the client library asks for,
//      and coords, the wire default), diamond and explicit alternating, R
//      times (default 5) after one untimed run each: wall time from the
//      call to the last message, the client parsing every message and
//      reading every coordinate (a checksum, compared between the two
//      sources), and the CPU seconds of the server process and of this one;
//   3b. From the call until the client holds the simplex arrays, as
//      diamond records (expanded by the client library) and as
//      packed_vertices, alternating, R times after one untimed run each:
//      ExtractSimplices (the expanded simplices, d+1 packed points each:
//      the goal's figures) and ExtractToMesh (indexed: the vertex
//      numbering, a sort, on top); and the wire bytes of the records;
//   4. Refine: K (default 500) refine_diamond requests per mesh, one in
//      flight on one stream, each a random diamond of the current front
//      (DIAMONDS: the diamond of an extracted simplex; CUBES: a leaf cube's
//      centre); latency = Send to Read. Then the server is restarted on the
//      same data with the other --sync, R times (default 2 rounds of
//      sync=true and sync=false). Requests that changed nothing (their
//      diamond was refined meanwhile by an earlier closure) are counted and
//      left out.
// --quick: small meshes and counts (the ctest smoke run).
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <fstream>
#include <numeric>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/container/flat_hash_set.h"
#include "absl/strings/str_cat.h"
#include "bench/bench_util.h"
#include "bench/service_util.h"
#include "client/mesh_client.h"
#include "core/bisection/diamond.h"
#include "core/cubes/cube_mesh_generators.h"
#include "core/encoding/diamond_encoding.h"
#include DIAMESH_BENCH_USAGE  // kUsage: this file's header comment

using namespace diamesh;
using diamesh::bench::Clock;
using diamesh::bench::SecondsSince;
using diamesh::bench::Die;
using diamesh::bench::Must;
using diamesh::bench::Quantile;
using diamesh::bench::Median;
using diamesh::bench::Server;
namespace v1 = diamesh::v1;

namespace {

double ClientCpuSeconds() {
  rusage r;
  getrusage(RUSAGE_SELF, &r);
  return bench::TvSeconds(r.ru_utime) + bench::TvSeconds(r.ru_stime);
}

// diameshd --sync=SYNC --quiet on the data.
std::unique_ptr<Server> StartServer(const std::string& data_dir, bool sync,
                                    const std::string& log_path) {
  return bench::StartServer(data_dir, log_path,
                            {absl::StrCat("--sync=", sync ? "true" : "false"), "--quiet"});
}

std::string Millions(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v / 1e6);
  return b;
}

// --- sizes ---

struct FormBytes {
  uint64_t sst = 0, memtable = 0, total = 0;
};

std::pair<FormBytes, FormBytes> Sizes(const client::MeshClient& c, const std::string& name,
                                      bool compact) {
  v1::StatsRequest req;
  req.set_name(name);
  req.set_compact(compact);
  const v1::StatsResponse r = Must(c.Stats(req), "Stats " + name);
  FormBytes d, e;
  for (const v1::StorageBytes& b : r.storage()) {
    FormBytes& f = b.form() == v1::STORAGE_FORM_EXPLICIT ? e : d;
    f.sst = b.sst_bytes();
    f.memtable = b.memtable_bytes();
    f.total = b.total_bytes();
  }
  return {d, e};
}

// --- extraction ---

struct ExtractRun {
  double wall = 0, client_cpu = 0, server_cpu = 0;
  uint64_t simplices = 0, messages = 0, wire_bytes = 0, checksum = 0;
};

ExtractRun TimeExtract(const client::MeshClient& c, const Server& s, const std::string& name,
                       v1::ExtractSource source, v1::VertexEncoding encoding, bool count_bytes) {
  v1::ExtractRequest req;
  req.set_name(name);
  req.set_source(source);
  req.set_vertex_encoding(encoding);
  ExtractRun run;
  const double c0 = ClientCpuSeconds(), s0 = s.CpuSeconds();
  const auto t0 = Clock::now();
  Must(c.Extract(req,
                 [&](const v1::ExtractResponse& r) -> absl::Status {
                   const v1::Simplices& m = r.simplices();
                   const int d = m.dim();
                   uint64_t sum = 0;
                   if (encoding == v1::VERTEX_ENCODING_PACKED) {
                     // Every coordinate taken out of its vertex.
                     const int bits = PointKeyBits(d);
                     const uint64_t field = (uint64_t{1} << bits) - 1;
                     const uint64_t* p = m.packed_vertices().data();
                     const size_t n = static_cast<size_t>(m.packed_vertices_size());
                     for (size_t i = 0; i < n; ++i) {
                       for (int k = 0; k < d; ++k) sum += (p[i] >> (k * bits)) & field;
                     }
                     if (d) run.simplices += n / (d + 1);
                   } else {
                     const uint32_t* p = m.coords().data();
                     const size_t n = static_cast<size_t>(m.coords_size());
                     for (size_t i = 0; i < n; ++i) sum += p[i];
                     if (d) run.simplices += n / (d * (d + 1));
                   }
                   run.checksum += sum;
                   ++run.messages;
                   if (count_bytes) run.wire_bytes += r.ByteSizeLong();
                   return absl::OkStatus();
                 })
           .status(),
       "Extract " + name);
  run.wall = SecondsSince(t0);
  run.client_cpu = ClientCpuSeconds() - c0;
  run.server_cpu = s.CpuSeconds() - s0;
  return run;
}

// --- refinement ---

bench::RefineRound TimeRefines(const client::MeshClient& c, const std::string& name, int d,
                               const std::vector<Point>& centres) {
  bench::RefineRound out;
  bench::RefineTimer timer(c);
  for (const Point& p : centres) timer.TimeInto(bench::RefineDiamondRequest(name, d, p), out);
  return out;
}

// The refinable diamonds of a DIAMONDS mesh's front, shuffled: the diamonds
// of its simplices, less the finest ones. Extracted vertices come in the
// order of diamond.h, so a class-i simplex has the spine (v_0, v_{d-i}) and
// its diamond's centre is the spine's midpoint.
std::vector<Point> FrontDiamonds(const client::MeshClient& c, const std::string& name,
                                 std::mt19937_64& rng) {
  absl::flat_hash_set<uint64_t> seen;
  std::vector<Point> out;
  v1::ExtractRequest req;
  req.set_name(name);
  Must(c.Extract(req,
                 [&](const v1::ExtractResponse& r) -> absl::Status {
                   const v1::Simplices& m = r.simplices();
                   const int d = m.dim();
                   const size_t per = static_cast<size_t>(d * (d + 1));
                   for (size_t t = 0; per && t < m.coords_size() / per; ++t) {
                     const uint32_t* v = m.coords().data() + t * per;
                     for (int cls = 0; cls < d; ++cls) {
                       Point mid{};
                       bool whole = true;
                       for (int k = 0; k < d; ++k) {
                         const uint32_t s = v[k] + v[(d - cls) * d + k];
                         whole = whole && s % 2 == 0;
                         mid[k] = s / 2;
                       }
                       if (!whole) continue;
                       const auto dm = Diamond::FromCentre(d, m.grid(), mid);
                       if (!dm || dm->cls() != cls) continue;
                       if (seen.insert(PackPoint(d, mid)).second &&
                           !(dm->scale() == 0 && cls == d - 1)) {
                         out.push_back(mid);
                       }
                       break;
                     }
                   }
                   return absl::OkStatus();
                 })
           .status(),
       "Extract " + name);
  std::shuffle(out.begin(), out.end(), rng);
  return out;
}

int IntFlag(int argc, char** argv, const char* name, int def) {
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string_view(argv[i]) == name) return std::atoi(argv[i + 1]);
  }
  return def;
}

}  // namespace

int main(int argc, char** argv) {
  diamesh::bench::ExitOnHelp(argc, argv, kUsage);
  const bool quick = bench::HasFlag(argc, argv, "--quick");
  const bool keep = bench::HasFlag(argc, argv, "--keep");
  const int level = IntFlag(argc, argv, "--level", quick ? 4 : 7);
  const int grid = IntFlag(argc, argv, "--grid", quick ? 5 : 8);
  const double epsilon = quick ? 0.01 : 0.0007;
  const int reps = IntFlag(argc, argv, "--reps", quick ? 1 : 5);
  const int refines = IntFlag(argc, argv, "--refines", quick ? 20 : 500);
  const int rounds = IntFlag(argc, argv, "--rounds", quick ? 1 : 2);
  const int d = 3;
  std::string encoding = "both";
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string_view(argv[i]) == "--encoding") encoding = argv[i + 1];
  }
  std::vector<v1::VertexEncoding> encodings;
  if (encoding != "coords") encodings.push_back(v1::VERTEX_ENCODING_PACKED);
  if (encoding != "packed") encodings.push_back(v1::VERTEX_ENCODING_COORDS);

  const char* tmp = std::getenv("TMPDIR");
  std::string base = (std::filesystem::path(tmp && *tmp ? tmp : "/tmp") / "service_bench_XXXXXX").string();
  if (mkdtemp(base.data()) == nullptr) Die("mkdtemp failed");
  const std::string data = base + "/data", log = base + "/diameshd.log";
  std::printf("service_bench: data in %s, server log %s\n", data.c_str(), log.c_str());

  std::unique_ptr<Server> server = StartServer(data, /*sync=*/true, log);
  client::MeshClient c = bench::Connect(*server);

  // 1. The meshes.
  const CubeMesh sphere = Must(GenerateCubeMesh(d, GeneratorKind::kSphere, level), "generate");
  {
    v1::CreateMeshRequest req;
    req.set_name("sphere");
    req.set_dim(d);
    req.set_max_level(level + 1);
    req.set_kind(v1::MESH_KIND_CUBES);
    req.set_storage(v1::STORAGE_FORM_BOTH);
    Must(c.CreateMesh(req), "CreateMesh sphere");
    const auto t0 = Clock::now();
    Must(c.UploadCubes("sphere", sphere), "UploadCubes");
    std::printf("sphere: CUBES, sphere octree level %d, %zu cubes uploaded, max_level %d: "
                "upload + balance + triangulate + commit %.2f s\n",
                level, sphere.cubes.size(), level + 1, SecondsSince(t0));
  }
  {
    v1::CreateMeshRequest req;
    req.set_name("torus");
    req.set_dim(d);
    req.set_max_level(grid);
    req.set_kind(v1::MESH_KIND_DIAMONDS);
    req.set_storage(v1::STORAGE_FORM_BOTH);
    req.mutable_field()->mutable_synthetic()->set_kind("torus");
    Must(c.CreateMesh(req), "CreateMesh torus");
    v1::RefineRequest r;
    r.set_name("torus");
    r.mutable_refine_to_error()->set_epsilon(epsilon);
    r.mutable_refine_to_error()->set_relative(true);
    const auto t0 = Clock::now();
    for (const v1::RefineResponse& x : Must(c.RefineAll({r}), "refine_to_error")) {
      Must(client::RequestStatusToAbsl(x.status()), "refine_to_error");
    }
    std::printf("torus: DIAMONDS, grid %d, synthetic torus field, refine_to_error %g relative: "
                "%.2f s\n", grid, epsilon, SecondsSince(t0));
  }

  const std::vector<std::string> names = {"sphere", "torus"};
  // As committed, before any compaction (Stats' compact flushes every CF).
  std::vector<std::pair<FormBytes, FormBytes>> committed;
  for (const std::string& name : names) committed.push_back(Sizes(c, name, false));
  std::vector<uint64_t> simplices;
  bool size_goal = true, extract_goal = true, faster_goal = true, wire_goal = true;
  for (size_t mi = 0; mi < names.size(); ++mi) {
    const std::string& name = names[mi];
    const v1::Mesh m = Must(c.GetMesh(name), "GetMesh");
    simplices.push_back(m.counts().simplices());
    std::printf("\n%s: %" PRIu64 " simplices, %" PRIu64 " diamonds (%.2f simplices per diamond), "
                "%" PRIu64 " vertices\n",
                name.c_str(), m.counts().simplices(), m.counts().diamonds(),
                double(m.counts().simplices()) / m.counts().diamonds(), m.counts().vertices());

    // 2. Bytes on disk.
    const double S = double(m.counts().simplices());
    const auto& [d0, e0] = committed[mi];
    std::printf("  bytes as committed (memtables + SST): diamond %" PRIu64 " (mem %" PRIu64
                "), explicit %" PRIu64 " (mem %" PRIu64 "), explicit/diamond %.2f\n",
                d0.total, d0.memtable, e0.total, e0.memtable, double(e0.total) / d0.total);
    const auto t0 = Clock::now();
    auto [d1, e1] = Sizes(c, name, true);
    const double ratio = double(e1.total) / d1.total;
    const bool big = m.counts().simplices() >= 1'000'000;
    size_goal = size_goal && ratio >= 8 && big;
    std::printf("  bytes on disk after Stats compact (%.1f s; SST, zstd): diamond %" PRIu64
                " (%.3f B/simplex), explicit %" PRIu64 " (%.3f B/simplex): explicit/diamond = "
                "%.2fx (goal >= 8x on >= 1e6 tetrahedra: %s)\n",
                SecondsSince(t0), d1.total, d1.total / S, e1.total, e1.total / S, ratio,
                bench::PassFail(ratio >= 8 && big));

    // 3. Extract: per vertex encoding, the two sources alternating, after
    // one untimed run each (warm caches; it also counts the wire bytes).
    for (v1::VertexEncoding enc : encodings) {
      const char* enc_name = enc == v1::VERTEX_ENCODING_PACKED ? "packed_vertices" : "coords";
      std::vector<double> wall[2];
      ExtractRun best[2], warm[2];
      for (int r = -1; r < reps; ++r) {
        for (int si = 0; si < 2; ++si) {
          const v1::ExtractSource src = si == 0 ? v1::EXTRACT_SOURCE_DIAMOND : v1::EXTRACT_SOURCE_EXPLICIT;
          const ExtractRun run = TimeExtract(c, *server, name, src, enc, /*count_bytes=*/r < 0);
          if (run.simplices != m.counts().simplices()) {
            Die(absl::StrCat("Extract ", name, " gave ", run.simplices, " simplices of ",
                             m.counts().simplices()));
          }
          if (r < 0) {
            warm[si] = run;
            continue;
          }
          wall[si].push_back(run.wall);
          if (best[si].wall == 0 || run.wall < best[si].wall) best[si] = run;
        }
      }
      if (warm[0].checksum != warm[1].checksum) Die("Extract: diamond and explicit coordinates differ");
      std::printf("  Extract as %s (%.1f wire bytes per simplex, %" PRIu64 " messages):\n", enc_name,
                  double(warm[0].wire_bytes) / S, warm[0].messages);
      for (int si = 0; si < 2; ++si) {
        const ExtractRun& b = best[si];
        std::printf("    from %-8s: median %6.3f s = %6s M simplices/s wall (best %s M/s); best "
                    "run: server CPU %.2f s + client CPU %.2f s = %s M simplices per CPU second\n",
                    si == 0 ? "diamonds" : "explicit", Median(wall[si]),
                    Millions(S / Median(wall[si])).c_str(), Millions(S / b.wall).c_str(),
                    b.server_cpu, b.client_cpu,
                    Millions(S / std::max(1e-9, b.server_cpu + b.client_cpu)).c_str());
      }
      const double rate = S / Median(wall[0]);
      const double speedup = Median(wall[1]) / Median(wall[0]);
      const bool fast = rate >= 10e6;
      if (enc == encodings.front()) {  // the goals are judged on the first
        extract_goal = extract_goal && fast;
        faster_goal = faster_goal && speedup >= 1;
      }
      std::printf("    diamonds/explicit throughput (medians of %d): %.2fx (goal >= 1: %s); "
                  "diamonds %s M/s (goal >= 10 M/s: %s)\n",
                  reps, speedup, bench::PassFail(speedup >= 1), Millions(rate).c_str(),
                  bench::PassFail(fast));
    }

    // 3b. End to end into the client's arrays (ExtractToMesh, with the
    // GetMesh hint): the records expanded by the client library against
    // packed_vertices, alternating, medians of reps after one untimed run.
    {
      uint64_t record_bytes = 0;
      v1::ExtractRequest raw;
      raw.set_name(name);
      raw.set_vertex_encoding(v1::VERTEX_ENCODING_DIAMONDS);
      Must(c.Extract(raw,
                     [&](const v1::ExtractResponse& r) {
                       record_bytes += r.ByteSizeLong();
                       return absl::OkStatus();
                     }),
           "Extract as diamonds");
      // [indexed][encoding]: the median wall time.
      double median[2][2], client_cpu[2][2], server_cpu[2][2];
      for (int indexed = 0; indexed < 2; ++indexed) {
        std::vector<double> wall[2], ccpu[2], scpu[2];
        for (int r = -1; r < reps; ++r) {
          for (int ei = 0; ei < 2; ++ei) {
            v1::ExtractRequest req;
            req.set_name(name);
            req.set_vertex_encoding(ei == 0 ? v1::VERTEX_ENCODING_DIAMONDS
                                            : v1::VERTEX_ENCODING_PACKED);
            const double c0 = ClientCpuSeconds(), s0 = server->CpuSeconds();
            const auto t0 = Clock::now();
            const uint64_t got =
                indexed ? Must(c.ExtractToMesh(req, {}, {m.counts().simplices()}), "ExtractToMesh")
                              .mesh.num_simplices()
                        : Must(c.ExtractSimplices(req, {}, {m.counts().simplices()}),
                               "ExtractSimplices")
                              .num_simplices();
            const double t = SecondsSince(t0);
            if (got != m.counts().simplices()) {
              Die(absl::StrCat("Extract ", name, " gave ", got, " simplices"));
            }
            if (r >= 0) {
              wall[ei].push_back(t);
              ccpu[ei].push_back(ClientCpuSeconds() - c0);
              scpu[ei].push_back(server->CpuSeconds() - s0);
            }
          }
        }
        for (int ei = 0; ei < 2; ++ei) {
          median[indexed][ei] = Median(wall[ei]);
          client_cpu[indexed][ei] = Median(ccpu[ei]);
          server_cpu[indexed][ei] = Median(scpu[ei]);
        }
      }
      const double rate = S / median[0][0];
      const double ratio = median[0][1] / median[0][0];
      const double bytes = double(record_bytes) / S;
      wire_goal = wire_goal && rate >= 100e6 && ratio >= 5 && bytes <= 1;
      std::printf("  ExtractSimplices (request to the client's expanded simplices), medians of %d: "
                  "diamonds (%.3f wire bytes per simplex, goal <= 1: %s) %s M simplices/s (goal "
                  ">= 100 M/s: %s), packed_vertices %s M/s: diamonds/packed = %.2fx (goal >= 5: "
                  "%s)\n",
                  reps, bytes, bench::PassFail(bytes <= 1), Millions(rate).c_str(),
                  bench::PassFail(rate >= 100e6), Millions(S / median[0][1]).c_str(), ratio,
                  bench::PassFail(ratio >= 5));
      std::printf("    CPU ns per simplex, client / server: diamonds %.1f / %.1f, packed_vertices "
                  "%.1f / %.1f\n",
                  client_cpu[0][0] / S * 1e9, server_cpu[0][0] / S * 1e9,
                  client_cpu[0][1] / S * 1e9, server_cpu[0][1] / S * 1e9);
      std::printf("  ExtractToMesh (indexed: the vertices numbered too), medians of %d: diamonds "
                  "%s M simplices/s, packed_vertices %s M/s: diamonds/packed = %.2fx\n",
                  reps, Millions(S / median[1][0]).c_str(), Millions(S / median[1][1]).c_str(),
                  median[1][1] / median[1][0]);
    }
  }

  // 4. Refine: targets from the current fronts.
  std::mt19937_64 rng(20240501);
  std::vector<Point> diamond_targets = FrontDiamonds(c, "torus", rng);
  const CubeMesh balanced = Balance(sphere, Connectivity::kEdge);
  std::vector<Point> cube_targets = bench::LeafCentres(balanced, level + 1, rng);
  const size_t per_round = static_cast<size_t>(refines);
  const size_t need = per_round * 2 * rounds;
  if (diamond_targets.size() < need || cube_targets.size() < need) {
    Die("not enough front diamonds for the refinements asked");
  }
  std::printf("\nRefine: single refine_diamond requests, one in flight, %zu per mesh and round; "
              "targets: random front diamonds (torus) and leaf-cube centres (sphere)\n",
              per_round);
  struct Pool {
    std::vector<double> ms;
    uint64_t noops = 0, n = 0;
  };
  Pool pools[2][2];  // [sync][mesh]
  size_t next = 0;
  for (int round = 0; round < rounds; ++round) {
    for (bool sync : {true, false}) {
      if (!(round == 0 && sync)) {
        server->Kill(SIGTERM);
        server.reset();
        const auto t0 = Clock::now();
        server = StartServer(data, sync, log);
        std::printf("  restarted diameshd --sync=%s on the same data: serving after %.2f s\n",
                    sync ? "true" : "false", SecondsSince(t0));
        c = bench::Connect(*server);
      }
      for (int mi = 0; mi < 2; ++mi) {
        const std::string& name = names[mi];
        const std::vector<Point>& t = mi == 0 ? cube_targets : diamond_targets;
        const std::vector<Point> these(t.begin() + next, t.begin() + next + per_round);
        const bench::RefineRound r = TimeRefines(c, name, d, these);
        const uint64_t after = Must(c.GetMesh(name), "GetMesh").counts().simplices();
        std::printf("  round %d --sync=%-5s %-7s (%" PRIu64 " simplices after): p50 %.3f ms, "
                    "p99 %.3f ms, max %.3f ms over %zu refinements (%" PRIu64 " no-ops left out)\n",
                    round + 1, sync ? "true" : "false", name.c_str(), after,
                    Quantile(r.ms, 0.5), Quantile(r.ms, 0.99),
                    r.ms.empty() ? 0 : *std::max_element(r.ms.begin(), r.ms.end()), r.ms.size(),
                    r.noops);
        Pool& p = pools[sync][mi];
        p.ms.insert(p.ms.end(), r.ms.begin(), r.ms.end());
        p.noops += r.noops;
      }
      next += per_round;
    }
  }
  std::printf("\nSummary (3D; this run)\n");
  for (size_t mi = 0; mi < names.size(); ++mi) {
    for (bool sync : {true, false}) {
      const Pool& p = pools[sync][mi];
      std::printf("  Refine %-7s (%" PRIu64 " simplices) --sync=%-5s p50 %.3f ms  p99 %.3f ms  "
                  "(%zu refinements)\n",
                  names[mi].c_str(), simplices[mi], sync ? "true" : "false", Quantile(p.ms, 0.5),
                  Quantile(p.ms, 0.99), p.ms.size());
    }
  }
  std::printf("  goals: bytes explicit/diamond >= 8x: %s; Extract (%s) from diamonds >= 10 M/s: "
              "%s, not slower than from explicit: %s\n",
              bench::PassFail(size_goal),
              encodings.front() == v1::VERTEX_ENCODING_PACKED ? "packed_vertices" : "coords",
              bench::PassFail(extract_goal), bench::PassFail(faster_goal));
  std::printf("  goals: ExtractSimplices as diamonds >= 100 M/s, >= 5x packed_vertices, <= 1 wire "
              "byte per simplex: %s\n",
              bench::PassFail(wire_goal));
  server->Kill(SIGTERM);
  server.reset();
  if (!keep) std::filesystem::remove_all(base);
  return 0;
}
