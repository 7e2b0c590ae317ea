// Benchmark of diamesh::Balance (3D, edge connectivity).
//
//  1. Against p4est's p8est_balance(P8EST_CONNECT_EDGE) on the same octree,
//     refined around a sphere (GenerateCubeMesh(3, kSphere, 10): 6.5 M input
//     octants, 8.1 M after balancing), single process. Only the balance call
//     is timed, min of 3 runs each; the outputs are compared octant by octant.
//     The figure is the throughput ratio diamesh/p4est, both measured in this
//     run. Skipped, saying so, when the build did not find p4est.
//  2. Scaling: time per output cube of Balance on the two mesh families of
//     ScalingFamilies (ShellsMesh levels 5 to 10, 1.0e4 to 1.17e7 output
//     cubes; 1 to 1000 copies of ShellsMesh(5), 1.0e4 to 1.0e7), cold (each
//     run in a fresh process, one per round) and warm (a Balancer and
//     output reused); sizes of a family measured round-robin, the fastest
//     round of each (warm: the mean of at least 0.1 s of runs per round),
//     and each size's time over
//     the smallest size's, measured right after it in every round
//     (median); both spreads are printed against 1.3.
//
// Usage: balance_bench [--quick] [--scaling] [--rounds R]
//   --quick: small sizes, a few seconds; --scaling: section 2 only;
//   --rounds: of the scaling section (default 5, --quick 2)
#include <cstdint>
#include <cstdio>
#include <tuple>
#include <vector>

#include "absl/container/flat_hash_set.h"
#include "bench/bench_util.h"
#include "core/cubes/balance.h"
#include "core/cubes/cube_mesh_generators.h"
#include "core/grid/cube_mesh.h"
#include "core/grid/hypercube.h"

#ifdef DIAMESH_HAVE_P4EST
#include <p8est.h>
#include <p8est_extended.h>
#include <sc.h>
#endif
#include DIAMESH_BENCH_USAGE  // kUsage: this file's header comment

namespace diamesh::bench {
namespace {

constexpr int kDim = 3;

#ifdef DIAMESH_HAVE_P4EST
// A tree node as one integer: its Morton code with a leading 1 bit.
uint64_t NodeKey(int level, uint64_t code) { return code | (uint64_t{1} << (kDim * level)); }

using Octant = std::tuple<int, uint32_t, uint32_t, uint32_t>;  // level, x, y, z

// Octants in p4est's coordinates: units of 2^-19 of the root (P8EST_ROOT_LEN).
std::vector<Octant> ToOctants(const CubeMesh& mesh) {
  constexpr int kRootLevel = P8EST_MAXLEVEL;
  std::vector<Octant> v;
  v.reserve(mesh.cubes.size());
  for (const Cube& c : mesh.cubes) {
    const int s = kRootLevel - c.level;
    v.emplace_back(c.level, c.pos[0] << s, c.pos[1] << s, c.pos[2] << s);
  }
  return v;
}

int RefineAncestors(p8est_t* p8est, p4est_topidx_t, p8est_quadrant_t* q) {
  const auto* split = static_cast<const absl::flat_hash_set<uint64_t>*>(p8est->user_pointer);
  const int s = P8EST_MAXLEVEL - q->level;
  Point pos{};
  pos[0] = static_cast<uint32_t>(q->x) >> s;
  pos[1] = static_cast<uint32_t>(q->y) >> s;
  pos[2] = static_cast<uint32_t>(q->z) >> s;
  return split->contains(NodeKey(q->level, MortonEncode(kDim, q->level, pos)));
}

std::vector<Octant> LeavesOf(p8est_t* p8est) {
  std::vector<Octant> v;
  v.reserve(p8est->local_num_quadrants);
  for (p4est_topidx_t t = p8est->first_local_tree; t <= p8est->last_local_tree; ++t) {
    p8est_tree_t* tree = p8est_tree_array_index(p8est->trees, t);
    for (size_t i = 0; i < tree->quadrants.elem_count; ++i) {
      const p8est_quadrant_t* q = p8est_quadrant_array_index(&tree->quadrants, i);
      v.emplace_back(q->level, q->x, q->y, q->z);
    }
  }
  return v;
}

// Section 1. Returns false when the outputs differ.
bool CompareWithP4est(const CubeMesh& input, int reps) {
  // The strict ancestors of the input leaves: the nodes p8est_refine splits.
  absl::flat_hash_set<uint64_t> split;
  for (const Cube& c : input.cubes) {
    uint64_t code = MortonEncode(kDim, c.level, c.pos);
    for (int l = c.level - 1; l >= 0; --l) {
      code >>= kDim;
      if (!split.insert(NodeKey(l, code)).second) break;  // ancestors are in
    }
  }
  p8est_connectivity_t* conn = p8est_connectivity_new_unitcube();
  const auto tb = Clock::now();
  p8est_t* base = p8est_new_ext(sc_MPI_COMM_WORLD, conn, 0, 0, 1, 0, nullptr, &split);
  p8est_refine(base, 1, RefineAncestors, nullptr);
  const double build_s = SecondsSince(tb);
  std::vector<Octant> in_p4 = LeavesOf(base);
  if (in_p4 != ToOctants(input)) {
    std::printf("p4est: the refined input forest differs from the diamesh input\n");
    p8est_destroy(base);
    p8est_connectivity_destroy(conn);
    return false;
  }
  in_p4 = {};
  std::printf("p4est input forest built in %.3f s (not timed below): %lld octants\n",
              build_s, static_cast<long long>(base->local_num_quadrants));

  // The runs alternate, so that a burst of load on the shared machine hits
  // both sides alike; each side keeps its fastest run.
  CubeMesh ours;
  p8est_t* theirs = nullptr;
  RunStats diamesh_run, p4est_run;
  for (int r = 0; r < reps; ++r) {
    ours = {};
    const RunStats a = Measure([&] { ours = Balance(input, Connectivity::kEdge); });
    if (a.wall < diamesh_run.wall) diamesh_run = a;
    if (theirs) p8est_destroy(theirs);
    theirs = p8est_copy(base, 0);
    const RunStats b = Measure([&] { p8est_balance(theirs, P8EST_CONNECT_EDGE, nullptr); });
    if (b.wall < p4est_run.wall) p4est_run = b;
  }
  const double diamesh_s = diamesh_run.wall, p4est_s = p4est_run.wall;
  const std::vector<Octant> a = ToOctants(ours);
  std::vector<Octant> b = LeavesOf(theirs);
  const bool same_order = a == b;
  bool identical = same_order;
  if (!identical && a.size() == b.size()) {
    std::vector<Octant> sa = a;
    std::sort(sa.begin(), sa.end());
    std::sort(b.begin(), b.end());
    identical = sa == b;
  }
  const size_t out = ours.cubes.size();
  std::printf("octants in: %zu  out: diamesh %zu, p4est %lld\n", input.cubes.size(),
              out, static_cast<long long>(theirs->local_num_quadrants));
  std::printf("diamesh Balance:  %.6f s (user %.3f, sys %.3f)  %.2f M octants/s out\n",
              diamesh_s, diamesh_run.user, diamesh_run.sys, out / diamesh_s * 1e-6);
  std::printf("p8est_balance:    %.6f s (user %.3f, sys %.3f)  %.2f M octants/s out\n",
              p4est_s, p4est_run.user, p4est_run.sys,
              theirs->local_num_quadrants / p4est_s * 1e-6);
  std::printf("throughput ratio diamesh/p4est: %.2f\n",
              (out / diamesh_s) / (theirs->local_num_quadrants / p4est_s));
  std::printf("identical: %s%s\n", identical ? "yes" : "no",
              identical ? (same_order ? " (same octants, same order)" : " (same set)") : "");
  p8est_destroy(theirs);
  p8est_destroy(base);
  p8est_connectivity_destroy(conn);
  return identical;
}
#endif

// Section 2, one mesh family (its unbalanced meshes are the inputs): cold
// (each run in a fresh process) and warm (one Balancer and output reused
// per size), round-robin.
void Scaling(const ScalingFamily& family, int rounds) {
  std::vector<CubeMesh> inputs;
  for (int p : family.params) inputs.push_back(family.make(p, false));
  const size_t n = inputs.size();
  std::vector<CubeMesh> outs(n), warm_outs(n);
  std::vector<Balancer> balancers(n);
  std::vector<TimedJob> cold_jobs, warm_jobs;
  for (size_t i = 0; i < n; ++i) {
    cold_jobs.push_back({[&, i] { outs[i] = Balance(inputs[i], Connectivity::kEdge); },
                         [&, i] { outs[i] = {}; }});
    warm_jobs.push_back(
        {[&, i] { balancers[i].Run(inputs[i], Connectivity::kEdge, warm_outs[i]); }});
  }
  std::vector<ScalingRow> cold, warm;
  MeasureColdAndWarm(family, cold_jobs, warm_jobs, rounds, cold, warm);
  for (size_t i = 0; i < n; ++i) {
    outs[i] = Balance(inputs[i], Connectivity::kEdge);  // the cold runs' are in their children
    if (warm_outs[i].cubes != outs[i].cubes) {
      std::fprintf(stderr, "Balancer and Balance differ at %s %d\n", family.param,
                   family.params[i]);
      std::exit(2);
    }
    cold[i].cubes = warm[i].cubes = outs[i].cubes.size();  // per output cube
  }
  std::printf("\n%s: %d rounds over all sizes, cold then warm; the fastest round of each "
              "(warm: mean of >= 0.1 s of runs after an untimed one; cold: one run in a fresh process)\n",
              family.name, rounds);
  std::printf("(cubes = output cubes; the input is the family's unbalanced mesh)\n");
  std::printf("cold: each run in a fresh process (Balance)\n");
  PrintScaling("Balance (cold)", family, cold, 1.3);
  std::printf("warm: one Balancer and output reused\n");
  PrintScaling("Balance (warm)", family, warm, 1.3);
}

int Main(int argc, char** argv) {
  const bool quick = HasFlag(argc, argv, "--quick");
  const int rounds = IntFlag(argc, argv, "--rounds", quick ? 2 : 5, 1, 1000);
  const int compare_level = quick ? 6 : 10;
  bool ok = true;

  if (!HasFlag(argc, argv, "--scaling")) {
    std::printf("== diamesh::Balance vs p8est_balance, 3D, connect edge, sphere level %d%s ==\n",
                compare_level, quick ? " (--quick)" : "");
    const CubeMesh input = ValueOrDie(
        GenerateCubeMesh(kDim, GeneratorKind::kSphere, compare_level), "GenerateCubeMesh");
#ifdef DIAMESH_HAVE_P4EST
    sc_init(sc_MPI_COMM_WORLD, 0, 0, nullptr, SC_LP_SILENT);
    p4est_init(nullptr, SC_LP_SILENT);
    ok = CompareWithP4est(input, 3) && ok;
    sc_finalize();
#else
    std::printf("p4est comparison SKIPPED: p4est was not found when this was built\n");
    const double s = MinSeconds(3, [&] { DoNotOptimize(Balance(input, Connectivity::kEdge).cubes.size()); });
    std::printf("octants in: %zu  diamesh Balance: %.6f s\n", input.cubes.size(), s);
#endif
  }

  std::printf("\n== Balance scaling ==\n");
  std::printf("first touch of fresh 4 KiB pages on this machine: %.2f us/page\n",
              FirstTouchMicrosPerPage());
  for (const ScalingFamily& family : ScalingFamilies(quick)) Scaling(family, rounds);
  return ok ? 0 : 1;
}

}  // namespace
}  // namespace diamesh::bench

int main(int argc, char** argv) {
  diamesh::bench::ExitOnHelp(argc, argv, kUsage);
#ifdef DIAMESH_HAVE_P4EST
  // A singleton MPI process; Open MPI refuses root without these.
  setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 0);
  setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 0);
  if (sc_MPI_Init(&argc, &argv) != sc_MPI_SUCCESS) {
    std::fprintf(stderr, "MPI_Init failed\n");
    return 2;
  }
  const int rc = diamesh::bench::Main(argc, argv);
  sc_MPI_Finalize();
  return rc;
#else
  return diamesh::bench::Main(argc, argv);
#endif
}
