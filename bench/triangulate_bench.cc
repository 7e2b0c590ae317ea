// Benchmark of diamesh::Triangulate (Sigma_h with deduplicated vertices),
// one core.
//
//  1. Throughput, in output simplices per second, on edge-balanced sphere
//     meshes: 3D level 9 (2.0 M cubes) and 4D level 6 (1.1 M cubes), with
//     validate=false and cell_data=false (targets: 20 M/s in 3D, 10 M/s in
//     4D), and with cell_data=true. Noise baseline in the same run: a plain
//     copy of the output arrays into fresh vectors (allocation, page faults
//     and memcpy), printed as the ratio Triangulate / copy.
//     Memory, in a forked child (fresh heap) per configuration: the peak RSS
//     during Triangulate minus the RSS just before it (VmHWM reset through
//     /proc/self/clear_refs), per output simplex, next to the bytes of the
//     output arrays (size and capacity) per simplex.
//  2. Against CGAL's Delaunay_triangulation_3 (Epick, range insert, which
//     sorts spatially) of the same vertex set: 3D sphere level 8.
//  3. Scaling: time per cube on two 3D mesh families (ScalingFamilies):
//     ShellsMesh levels 5 to 10 (1.0e4 to 1.17e7 cubes, whose mix of cubes
//     changes with the level) and 1 to 1000 copies of ShellsMesh(5) (1.0e4
//     to 1.0e7 cubes, one mix), cold (one run per round in a fresh process:
//     a fresh Triangulator, output and heap) and warm (all reused); all
//     sizes of a family measured round-robin, the fastest round of each
//     (warm: the mean of at least 0.1 s of runs per round), and each
//     size's time over the smallest size's,
//     measured right after it in every round (median). Both spreads
//     are printed against 1.3 (max/min).
//
// Sections 1 and 2: the min of several runs (at least 3).
// Usage: triangulate_bench [--quick] [--scaling] [--rounds R]
//        triangulate_bench --once level|tiles P
//   --quick: small sizes, a few seconds; --scaling: section 3 only;
//   --rounds: of the scaling section (default 5, --quick 2);
//   --once: one Triangulator run on one scaling mesh (ShellsMesh(P) or
//     TiledShellsMesh(P)), nothing else, for counting its instructions
//     under callgrind (scripts/triangulate-instructions.sh)
#include <malloc.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string_view>
#include <vector>

#include "bench/bench_util.h"
#include "core/bisection/triangulate.h"
#include "core/grid/cube_mesh.h"
#include "core/grid/simplex_mesh.h"

#ifdef DIAMESH_HAVE_CGAL
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#endif
#include DIAMESH_BENCH_USAGE  // kUsage: this file's header comment

namespace diamesh::bench {
namespace {

TriangulateOptions Options(bool cell_data) {
  TriangulateOptions o;
  o.validate = false;
  o.cell_data = cell_data;
  return o;
}

SimplexMesh Run(const CubeMesh& mesh, bool cell_data) {
  return ValueOrDie(Triangulate(mesh, Options(cell_data)), "Triangulate");
}

template <typename T>
size_t Bytes(const std::vector<T>& v) { return v.size() * sizeof(T); }
template <typename T>
size_t CapacityBytes(const std::vector<T>& v) { return v.capacity() * sizeof(T); }

size_t OutputBytes(const SimplexMesh& m) {
  return Bytes(m.coords) + Bytes(m.simplices) + Bytes(m.level) + Bytes(m.diamond_class);
}
size_t OutputCapacityBytes(const SimplexMesh& m) {
  return CapacityBytes(m.coords) + CapacityBytes(m.simplices) +
         CapacityBytes(m.level) + CapacityBytes(m.diamond_class);
}

// The noise baseline: a plain memory-bound pass over the output arrays,
// copied into buffers that are already touched (no page faults timed).
double CopySeconds(const SimplexMesh& m) {
  static std::vector<uint32_t> s, c;
  s.assign(m.simplices.size(), 1);
  c.assign(m.coords.size(), 1);
  const auto t0 = Clock::now();
  std::memcpy(s.data(), m.simplices.data(), Bytes(m.simplices));
  std::memcpy(c.data(), m.coords.data(), Bytes(m.coords));
  DoNotOptimize(s.data());
  DoNotOptimize(c.data());
  const double sec = SecondsSince(t0);
  DoNotOptimize(s.back() + c.back());
  return sec;
}

// The same copy into freshly allocated vectors: adds the first-touch page
// faults, which the output arrays of Triangulate also pay.
double FreshCopySeconds(const SimplexMesh& m) {
  const auto t0 = Clock::now();
  std::vector<uint32_t> s(m.simplices.size()), c(m.coords.size());
  std::memcpy(s.data(), m.simplices.data(), Bytes(m.simplices));
  std::memcpy(c.data(), m.coords.data(), Bytes(m.coords));
  DoNotOptimize(s.data());
  DoNotOptimize(c.data());
  const double sec = SecondsSince(t0);
  DoNotOptimize(s.back() + c.back());
  return sec;
}

// Peak extra memory of one Triangulate call, in a fresh child process.
struct MemoryFigures {
  double peak_delta_bytes;
  double output_bytes;
  double output_capacity_bytes;
  double simplices;
  bool reset_ok;
};

MemoryFigures MeasureMemory(int d, int level, bool cell_data) {
  const std::vector<double> v = RunInChild([&] {
    const CubeMesh mesh = BalancedSphere(d, level);
    malloc_trim(0);  // give the generator's freed memory back first
    const long long before = ProcStatusBytes("VmRSS");
    const bool reset = ResetPeakRss();
    const SimplexMesh out = Run(mesh, cell_data);
    const long long peak = ProcStatusBytes("VmHWM");
    return std::vector<double>{static_cast<double>(peak - before),
                               static_cast<double>(OutputBytes(out)),
                               static_cast<double>(OutputCapacityBytes(out)),
                               static_cast<double>(out.num_simplices()),
                               reset ? 1.0 : 0.0};
  });
  return {v[0], v[1], v[2], v[3], v[4] != 0};
}

// Section 1 for one dimension. Returns whether the target was met.
bool Throughput(int d, int level, double target_per_s, int reps) {
  const CubeMesh mesh = BalancedSphere(d, level);
  RunStats plain, with_cd;
  double copy = std::numeric_limits<double>::infinity(), fresh_copy = copy;
  size_t simplices = 0, vertices = 0;
  for (int r = 0; r < reps; ++r) {
    {
      SimplexMesh out;
      const RunStats s = Measure([&] { out = Run(mesh, false); });
      if (s.wall < plain.wall) plain = s;
      simplices = out.num_simplices();
      vertices = out.num_vertices();
      copy = std::min(copy, CopySeconds(out));
      fresh_copy = std::min(fresh_copy, FreshCopySeconds(out));
    }
    SimplexMesh out;
    const RunStats s = Measure([&] { out = Run(mesh, true); });
    if (s.wall < with_cd.wall) with_cd = s;
  }
  // Warm: one Triangulator and one output mesh reused, as a server or a
  // time-stepping simulation would; no fresh pages after the first run.
  RunStats warm;
  {
    Triangulator t;
    SimplexMesh out;
    TriangulateOptions o = Options(false);
    (void)t.Run(mesh, o, out);
    for (int r = 0; r < reps; ++r) {
      const RunStats s = Measure([&] { (void)t.Run(mesh, o, out); });
      if (s.wall < warm.wall) warm = s;
    }
  }
  const double rate = simplices / plain.wall;
  const double warm_rate = simplices / warm.wall;
  const bool ok = rate >= target_per_s;
  std::printf("%dD sphere level %d, balanced: %zu cubes -> %zu simplices, %zu vertices\n",
              d, level, mesh.cubes.size(), simplices, vertices);
  std::printf("  cell_data=false: %.6f s (user %.3f, sys %.3f)  %.2f M simplices/s  "
              "target >= %.0f M/s: %s  [per CPU second: %.2f M/s]\n", plain.wall, plain.user,
              plain.sys, rate * 1e-6, target_per_s * 1e-6, PassFail(ok),
              simplices / (plain.user + plain.sys) * 1e-6);
  std::printf("  warm (Triangulator and output reused): %.6f s (user %.3f, sys %.3f)  "
              "%.2f M simplices/s  target >= %.0f M/s: %s\n", warm.wall, warm.user, warm.sys,
              warm_rate * 1e-6, target_per_s * 1e-6, PassFail(warm_rate >= target_per_s));
  std::printf("  cell_data=true:  %.6f s (user %.3f, sys %.3f)  %.2f M simplices/s  "
              "[per CPU second: %.2f M/s]\n", with_cd.wall, with_cd.user, with_cd.sys,
              simplices / with_cd.wall * 1e-6, simplices / (with_cd.user + with_cd.sys) * 1e-6);
  std::printf("  baseline memcpy of the output arrays (%.0f MiB) into touched buffers: "
              "%.6f s; Triangulate/copy = %.1f\n",
              (simplices * (d + 1.0) + vertices * d) * 4 / (1 << 20), copy, plain.wall / copy);
  std::printf("  same copy into fresh vectors (with page faults): %.6f s; "
              "Triangulate/fresh copy = %.1f\n", fresh_copy, plain.wall / fresh_copy);
  for (bool cd : {false, true}) {
    const MemoryFigures m = MeasureMemory(d, level, cd);
    std::printf("  memory, cell_data=%s (fresh process): peak RSS delta %.1f B/simplex "
                "(%.0f MiB); output arrays %.1f B/simplex (capacity %.1f)%s\n",
                cd ? "true " : "false", m.peak_delta_bytes / m.simplices,
                m.peak_delta_bytes / (1 << 20), m.output_bytes / m.simplices,
                m.output_capacity_bytes / m.simplices,
                m.reset_ok ? "" : " [VmHWM reset failed: peak is since start]");
  }
  return ok;
}

// Section 2.
void CompareWithCgal(int level, int reps) {
  const CubeMesh mesh = BalancedSphere(3, level);
  std::printf("3D sphere level %d, balanced: %zu cubes\n", level, mesh.cubes.size());
#ifdef DIAMESH_HAVE_CGAL
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Delaunay = CGAL::Delaunay_triangulation_3<K>;
  SimplexMesh ours = Run(mesh, false);
  std::vector<K::Point_3> points;
  points.reserve(ours.num_vertices());
  for (size_t v = 0; v < ours.num_vertices(); ++v) {
    points.emplace_back(ours.coords[3 * v], ours.coords[3 * v + 1], ours.coords[3 * v + 2]);
  }
  double diamesh_s = std::numeric_limits<double>::infinity(), cgal_s = diamesh_s;
  size_t cells = 0;
  for (int r = 0; r < reps; ++r) {
    ours = {};
    auto t0 = Clock::now();
    ours = Run(mesh, false);
    diamesh_s = std::min(diamesh_s, SecondsSince(t0));
    t0 = Clock::now();
    Delaunay dt(points.begin(), points.end());
    cgal_s = std::min(cgal_s, SecondsSince(t0));
    cells = dt.number_of_finite_cells();
  }
  std::printf("  vertices: %zu; diamesh %zu simplices, CGAL Delaunay %zu finite cells\n",
              points.size(), ours.num_simplices(), cells);
  std::printf("  diamesh Triangulate: %.6f s  (%.2f M simplices/s)\n", diamesh_s,
              ours.num_simplices() / diamesh_s * 1e-6);
  std::printf("  CGAL Delaunay_triangulation_3 (Epick, range insert): %.6f s  "
              "(%.2f M cells/s)\n", cgal_s, cells / cgal_s * 1e-6);
  std::printf("  ratio CGAL seconds / diamesh seconds: %.1f\n", cgal_s / diamesh_s);
#else
  (void)reps;
  std::printf("CGAL comparison SKIPPED: CGAL was not found when this was built\n");
#endif
}

// Section 3, one mesh family: its meshes, outputs and Triangulators
// first; then cold and warm runs of every size, round-robin.
void Scaling(const ScalingFamily& family, int rounds) {
  std::vector<CubeMesh> meshes;
  for (int p : family.params) meshes.push_back(family.make(p, true));
  const size_t n = meshes.size();
  std::vector<SimplexMesh> outs(n), warm_outs(n);  // outs: in the cold runs' children
  std::vector<Triangulator> warm_state(n);
  std::vector<TimedJob> cold_jobs, warm_jobs;
  for (size_t i = 0; i < n; ++i) {
    cold_jobs.push_back({[&, i] { outs[i] = Run(meshes[i], false); }, [&, i] { outs[i] = {}; }});
    warm_jobs.push_back({[&, i] {
      if (!warm_state[i].Run(meshes[i], Options(false), warm_outs[i]).ok()) std::exit(2);
    }});
  }
  std::vector<ScalingRow> cold, warm;
  MeasureColdAndWarm(family, cold_jobs, warm_jobs, rounds, cold, warm);
  for (size_t i = 0; i < n; ++i) {
    cold[i].cubes = warm[i].cubes = meshes[i].cubes.size();
    cold[i].outputs = warm[i].outputs = warm_outs[i].num_simplices();
  }
  std::printf("\n%s: %d rounds over all sizes, cold then warm; the fastest round of each "
              "(warm: mean of >= 0.1 s of runs after an untimed one; cold: one run in a fresh process)\n",
              family.name, rounds);
  std::printf("cold: each run in a fresh process (a fresh Triangulator, output and heap)\n");
  PrintScaling("Triangulate (cold)", family, cold, 1.3);
  std::printf("warm: one Triangulator and output reused\n");
  PrintScaling("Triangulate (warm)", family, warm, 1.3);
}

// --once: builds the mesh, then runs Triangulator::Run once and prints the
// counts. Returns the exit status.
int RunOnce(int argc, char** argv) {
  std::string_view family_param;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string_view(argv[i]) == "--once") family_param = argv[i + 1];
  }
  for (const ScalingFamily& family : ScalingFamilies(false)) {
    if (family_param != family.param) continue;
    const int lo = family.params.front(), hi = family.params.back();
    // IntFlag reads the number after the family's name.
    const int p = IntFlag(argc, argv, family.param, lo, lo, hi);
    const CubeMesh mesh = family.make(p, true);
    Triangulator t;
    SimplexMesh out;
    CheckOk(t.Run(mesh, Options(false), out), "Triangulate");
    std::printf("%s %d: cubes %zu simplices %zu\n", family.param, p, mesh.cubes.size(),
                out.num_simplices());
    return 0;
  }
  std::fprintf(stderr, "--once takes 'level P' (ShellsMesh) or 'tiles P' (TiledShellsMesh)\n");
  return 2;
}

int Main(int argc, char** argv) {
  if (HasFlag(argc, argv, "--once")) return RunOnce(argc, argv);
  const bool quick = HasFlag(argc, argv, "--quick");
  const int rounds = IntFlag(argc, argv, "--rounds", quick ? 2 : 5, 1, 1000);
  if (!HasFlag(argc, argv, "--scaling")) {
    std::printf("== Triangulate throughput (one core, validate=false)%s ==\n",
                quick ? " (--quick)" : "");
    Throughput(3, quick ? 5 : 9, 20e6, 3);
    Throughput(4, quick ? 3 : 6, 10e6, 3);

    std::printf("\n== Triangulate vs CGAL Delaunay_triangulation_3 ==\n");
    CompareWithCgal(quick ? 4 : 8, 3);
  }

  std::printf("\n== Triangulate scaling (validate=false, cell_data=false) ==\n");
  std::printf("first touch of fresh 4 KiB pages on this machine: %.2f us/page\n",
              FirstTouchMicrosPerPage());
  for (const ScalingFamily& family : ScalingFamilies(quick)) Scaling(family, rounds);
  return 0;
}

}  // namespace
}  // namespace diamesh::bench

int main(int argc, char** argv) {
  diamesh::bench::ExitOnHelp(argc, argv, kUsage);
  return diamesh::bench::Main(argc, argv);
}
