// The Section 6 pipeline, stage by stage, on synthetic 3D volumes of
// 33^3 to 257^3 samples (vertex grids of level N = 5 to 8).
//
//   pipeline_bench [--quick] [--field marschner-lobb|hydrogen|sphere|torus]
//                  [--eps E | --cubes-per-sample R]
//
// Stages, each timed on its own; C, balance and the meshes are the stages
// of `diamesh table1` (experiment/table1_pipeline.h, without cell data):
//   read     a raw float32 volume from a file (written beforehand, untimed)
//   C        top-down refinement while a cube's error exceeds epsilon
//            (RefineCubesByError; this is where the errors are evaluated)
//   balance  edge balancing of C
//   error    the error of every cube of the balanced C, reported in absolute
//            units and as a fraction of the range (what a user checks)
//   Sigma_h  the bisection triangulation of C (Algorithm 2)
//   Sigma_p  the Plantinga-Vegter triangulation of C
//   Sigma_d  the hierarchy of diamonds refined to epsilon, decoded
//   iso      vertex values of Sigma_h and its isosurface at mid-range
//
// Epsilon is E * range * 4^(5-N): the interpolation error of a smooth field
// shrinks with the square of the cell size, so this keeps the adaptive
// meshes at the same depth below the finest level, and their size
// proportional to the number of samples. (A fixed epsilon would give the
// same mesh at every resolution and measure only the read.) That holds
// for smooth fields; where it does not (hydrogen's balanced |C| per sample
// falls from 0.126 at 33^3 to 0.100 at 257^3), --cubes-per-sample R
// searches each size's epsilon (untimed) for |C| within 1% of R times the
// samples, so that every size does the same work per sample. It prints the
// CPU nanoseconds per sample of every stage and of the whole pipeline, warm
// (memory reused: the fastest of 4 round-robin rounds of all sizes, as the
// mean of the round's runs) and cold (one run in a fresh child process, the
// fastest of 3), the largest over the
// smallest per-sample time across sizes (goal: within 1.3), and the ratio
// of Sigma_p's build time to Sigma_h's.
#include <malloc.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "bench/bench_util.h"
#include "core/adapt/epsilon_search.h"
#include "core/adapt/interpolation_error.h"
#include "core/field/field_interpolation.h"
#include "core/field/synthetic_fields.h"
#include "core/field/volume_reader.h"
#include "core/surface/isosurface.h"
#include "experiment/table1_pipeline.h"
#include DIAMESH_BENCH_USAGE  // kUsage: this file's header comment

using namespace diamesh;
using diamesh::bench::Clock;
using diamesh::bench::SecondsSince;
using diamesh::bench::ValueOrDie;

namespace {

constexpr int kStages = 8;
constexpr const char* kStageNames[kStages] = {"read",    "C",       "balance", "error",
                                              "Sigma_h", "Sigma_p", "Sigma_d", "iso"};

struct Row {
  int N = 0;
  int64_t samples = 0;
  double eps = 0;
  double seconds[kStages] = {};  // warm CPU seconds
  double cold[kStages] = {};     // CPU seconds in a fresh process (MeasureColdInChildren)
  double cold_user[kStages] = {};  // of which user (not kernel) seconds
  int64_t cubes = 0, balanced = 0, tets_h = 0, tets_p = 0, tets_d = 0, iso_triangles = 0;
  double max_error_fraction = 0;
};

// CPU seconds (user + system) of this process so far. The machine is
// shared, so wall time includes other processes' turns; CPU time does not.
double CpuSeconds() {
  rusage r;
  getrusage(RUSAGE_SELF, &r);
  return bench::TvSeconds(r.ru_utime) + bench::TvSeconds(r.ru_stime);
}

// The user part of CpuSeconds: the kernel's work of providing fresh pages
// is system time.
double UserSeconds() {
  rusage r;
  getrusage(RUSAGE_SELF, &r);
  return bench::TvSeconds(r.ru_utime);
}

// One size's inputs and the latest output of every stage.
struct SizeState {
  Row row;
  std::string path;  // the raw volume on disk
  ScalarField synthetic;
  // The volume read back (on the heap, where the pipeline finds it however
  // SizeState moves).
  std::unique_ptr<ScalarField> field = std::make_unique<ScalarField>();
  ValueRange range;
  double max_error = 0;
  // One pipeline for all runs, as a pipeline over many volumes keeps it:
  // its triangulator's scratch is 2 MiB-aligned huge-page memory, which the
  // heap would otherwise hand back and fault in afresh on every call, and
  // its balancer's working sets and C are reused likewise.
  std::unique_ptr<Table1Pipeline> pipeline;
  TriangleMesh surface;
  bool first[kStages];
};

// [in] cubes_per_sample: 0 for the 4^(5-N) schedule of eps_factor, else
// the |C| per sample to search epsilon for.
SizeState Prepare(SyntheticKind kind, int N, double eps_factor, double cubes_per_sample,
                  const std::string& dir) {
  SizeState st;
  st.row.N = N;
  st.synthetic = ValueOrDie(SampleSynthetic(kind, 3, N), "SampleSynthetic");
  st.row.samples = st.synthetic.SampleCount();
  st.path = dir + "/volume_" + std::to_string(N) + ".raw";
  std::ofstream out(st.path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(st.synthetic.values.data()),
            static_cast<std::streamsize>(st.synthetic.values.size() * sizeof(float)));
  if (!out) {
    std::fprintf(stderr, "cannot write %s\n", st.path.c_str());
    std::exit(2);
  }
  st.range = st.synthetic.range();
  if (cubes_per_sample > 0) {
    // In a child process: the search's meshes would otherwise leave this
    // heap grown, and the cold runs below would not meet fresh pages.
    const auto target = static_cast<int64_t>(std::llround(cubes_per_sample * st.row.samples));
    st.row.eps = bench::RunInChild([&] {
      const EpsilonSearch found = SearchEpsilonForCubes(st.synthetic, N, target, 60);
      std::printf("N=%d: epsilon %.4g for |C| %lld (target %lld, %d meshes searched)%s%s\n",
                  N, found.epsilon, static_cast<long long>(found.cubes),
                  static_cast<long long>(target), found.evaluations,
                  found.within ? "" : ": ", found.note.c_str());
      return std::vector<double>{found.epsilon};
    })[0];
  } else {
    st.row.eps = eps_factor * st.range.span() * std::pow(4.0, 5 - N);
  }
  // Without cell data: the benchmark times the triangulations themselves.
  st.pipeline = std::make_unique<Table1Pipeline>(*st.field, N, st.row.eps,
                                                 Table1PipelineOptions{.cell_data = false});
  std::fill_n(st.first, kStages, true);
  return st;
}

// One run of one stage: CPU and user seconds, and whether it was the
// stage's first run in this process.
struct StageRun {
  double cpu = 0, user = 0;
  bool first = false;
};

// Runs stage k of one size once, replacing that stage's output (freed
// untimed first).
StageRun RunStage(SizeState& st, int k) {
  Row& row = st.row;
  const int N = row.N;
  StageRun t;
  auto timed = [&](auto&& free_previous, auto&& run) {
    free_previous();
    const double t0 = CpuSeconds(), u0 = UserSeconds();
    run();
    t.cpu = CpuSeconds() - t0;
    t.user = UserSeconds() - u0;
    t.first = std::exchange(st.first[k], false);
  };
  Table1Pipeline& p = *st.pipeline;
  auto run = [&](Table1Stage stage) {
    bench::CheckOk(p.Run(stage), Table1StageName(stage));
  };
  switch (k) {
    case 0: {
      RawVolumeSpec spec;
      const int64_t side = (int64_t{1} << N) + 1;
      spec.dims = {side, side, side};
      spec.type = SampleType::kFloat32;
      timed([&] { *st.field = {}; }, [&] {
        std::ifstream in(st.path, std::ios::binary);
        *st.field = ValueOrDie(ReadRawVolume(in, st.path, spec), "ReadRawVolume");
      });
      if (st.field->values != st.synthetic.values) {
        std::fprintf(stderr, "N=%d: the volume read back differs from the one written\n", N);
        std::exit(2);
      }
      break;
    }
    case 1:
      timed([&] { p.Release(Table1Stage::kRefineCubes); },
            [&] { run(Table1Stage::kRefineCubes); });
      row.cubes = static_cast<int64_t>(p.outputs().refined_cubes.cubes.size());
      break;
    case 2:
      timed([] {}, [&] { run(Table1Stage::kBalance); });  // reuses C's memory
      row.balanced = static_cast<int64_t>(p.outputs().cubes.cubes.size());
      break;
    case 3:
      timed([] {}, [&] {
        double m = 0;
        for (const Cube& c : p.outputs().cubes.cubes) m = std::max(m, CubeError(*st.field, N, c));
        st.max_error = m;
      });
      row.max_error_fraction = ErrorFraction(st.max_error, st.range);
      break;
    case 4:
      timed([&] { p.Release(Table1Stage::kSigmaH); }, [&] { run(Table1Stage::kSigmaH); });
      row.tets_h = static_cast<int64_t>(p.outputs().sigma_h.num_simplices());
      break;
    case 5:
      timed([&] { p.Release(Table1Stage::kSigmaP); }, [&] { run(Table1Stage::kSigmaP); });
      row.tets_p = static_cast<int64_t>(p.outputs().sigma_p.num_simplices());
      break;
    case 6:
      timed([&] { p.Release(Table1Stage::kSigmaDExtract); }, [&] {
        run(Table1Stage::kSigmaDRefine);
        run(Table1Stage::kSigmaDExtract);
        p.Release(Table1Stage::kSigmaDRefine);  // the hierarchy is freed in the timing, as ever
      });
      row.tets_d = static_cast<int64_t>(p.outputs().sigma_d.num_simplices());
      break;
    case 7: {
      const double iso = 0.5 * (double{st.range.min} + double{st.range.max});
      const SimplexMesh& sigma_h = p.outputs().sigma_h;
      timed([&] { st.surface = {}; }, [&] {
        const std::vector<float> values = FieldAtVertices(*st.field, N, sigma_h);
        st.surface = ValueOrDie(ExtractIsosurface(sigma_h, values, iso), "ExtractIsosurface");
      });
      row.iso_triangles = static_cast<int64_t>(st.surface.num_cells());
      break;
    }
  }
  return t;
}

// Round-robin: every round runs the whole pipeline of every size (each
// stage at least once and for at least min_round CPU seconds), so that a
// burst of another tenant's load slows one round of every size rather
// than every run of one size. A stage's warm figure is the fastest round's
// mean run: every size then gets `rounds` samples of at least min_round
// seconds each (the fastest of single runs would favour the small sizes,
// whose many short runs include some that no other load touched).
// First runs are not in the means (MeasureColdInChildren has the cold
// figures).
void MeasureStagesInRounds(std::vector<SizeState>& sizes, int rounds, double min_round) {
  for (SizeState& st : sizes) {
    std::fill_n(st.row.seconds, kStages, std::numeric_limits<double>::infinity());
  }
  for (int r = 0; r < rounds; ++r) {
    for (SizeState& st : sizes) {
      for (int k = 0; k < kStages; ++k) {
        double warm = 0;
        int warm_runs = 0;
        do {
          const StageRun t = RunStage(st, k);
          if (!t.first) {
            warm += t.cpu;
            ++warm_runs;
          }
        } while (warm < min_round || warm_runs == 0);
        st.row.seconds[k] = std::min(st.row.seconds[k], warm / warm_runs);
      }
    }
  }
}

// The cold figures: each size's whole pipeline once, in a fresh child
// (RunInFreshChild) given back glibc's default mmap thresholds, so that
// every size meets fresh pages and the first use of its code and tables, as
// a user's one-off run does. (This process's first runs, in order of size,
// would charge the smallest size alone with the process's first uses.)
// Rounds of all sizes, `repeats` of them; the child with the smallest
// total is kept, since one 10 ms run is at the mercy of other tenants.
void MeasureColdInChildren(std::vector<SizeState>& sizes, int repeats) {
  std::vector<double> best(sizes.size(), std::numeric_limits<double>::infinity());
  for (int r = 0; r < repeats; ++r) {
    for (size_t i = 0; i < sizes.size(); ++i) {
      SizeState& st = sizes[i];
      const std::vector<double> v = bench::RunInFreshChild([&] {
        mallopt(M_MMAP_MAX, 65536);
        mallopt(M_MMAP_THRESHOLD, 128 << 10);
        mallopt(M_TRIM_THRESHOLD, 128 << 10);
        std::vector<double> out(2 * kStages);
        for (int k = 0; k < kStages; ++k) {
          const StageRun t = RunStage(st, k);
          out[k] = t.cpu;
          out[kStages + k] = t.user;
        }
        return out;
      });
      double total = 0;
      for (int k = 0; k < kStages; ++k) total += v[k];
      if (total < best[i]) {
        best[i] = total;
        std::copy_n(v.begin(), kStages, st.row.cold);
        std::copy_n(v.begin() + kStages, kStages, st.row.cold_user);
      }
    }
  }
}

using StageTimes = double (Row::*)[kStages];

double Total(const Row& r, StageTimes times) {
  double t = 0;
  for (double s : r.*times) t += s;
  return t;
}

// The largest over the smallest time per sample of the whole pipeline.
double PerSampleSpread(const std::vector<Row>& rows, StageTimes times) {
  double lo = 1e300, hi = 0;
  for (const Row& r : rows) {
    const double v = Total(r, times) / r.samples;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  return hi / lo;
}

void PrintTable(const char* title, const std::vector<Row>& rows, StageTimes times) {
  std::printf("\n%s\n%-9s", title, "samples");
  for (const char* s : kStageNames) std::printf(" %9s", s);
  std::printf(" %9s %10s\n", "total", "Msample/s");
  for (const Row& r : rows) {
    std::printf("%-9lld", static_cast<long long>(r.samples));
    for (double s : r.*times) std::printf(" %9.4f", s);
    std::printf(" %9.3f %10.2f\n", Total(r, times), r.samples / Total(r, times) * 1e-6);
  }
  std::printf("ns/sample\n");
  for (const Row& r : rows) {
    std::printf("%-9lld", static_cast<long long>(r.samples));
    for (double s : r.*times) std::printf(" %9.2f", s / r.samples * 1e9);
    std::printf(" %9.2f\n", Total(r, times) / r.samples * 1e9);
  }
  std::printf("%-9s", "max/min");
  for (int k = 0; k <= kStages; ++k) {
    double lo = 1e300, hi = 0;
    for (const Row& r : rows) {
      const double v = (k < kStages ? (r.*times)[k] : Total(r, times)) / r.samples;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    std::printf(" %9.2f", hi / lo);
  }
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  diamesh::bench::ExitOnHelp(argc, argv, kUsage);
  const bool quick = bench::HasFlag(argc, argv, "--quick");
  // Keep freed memory in the heap (no mmap, no trim), so that a repeated
  // stage reuses its pages: the warm figures then measure the algorithms,
  // not this VM's page faults, which cost about 11 us per 4 KiB page.
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, -1);
  SyntheticKind kind = SyntheticKind::kMarschnerLobb;
  double eps_factor = 0.02;
  double cubes_per_sample = 0;
  for (int i = 1; i + 1 < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--field") {
      std::optional<SyntheticKind> k = ParseSyntheticKind(argv[i + 1]);
      if (!k) {
        std::fprintf(stderr, "--field '%s': expected one of %s\n", argv[i + 1],
                     std::string(kSyntheticKindNames).c_str());
        return 2;
      }
      kind = *k;
    } else if (a == "--cubes-per-sample") {
      cubes_per_sample = std::atof(argv[i + 1]);
      if (!(cubes_per_sample > 0 && cubes_per_sample <= 1)) {
        std::fprintf(stderr, "--cubes-per-sample '%s': expected a number in (0, 1]\n",
                     argv[i + 1]);
        return 2;
      }
    } else if (a == "--eps") {
      eps_factor = std::atof(argv[i + 1]);
      if (!(eps_factor > 0)) {
        std::fprintf(stderr, "--eps '%s': expected a positive number\n", argv[i + 1]);
        return 2;
      }
    }
  }
  char dir_template[] = "/tmp/diamesh-pipeline-XXXXXX";
  const char* dir = mkdtemp(dir_template);
  if (dir == nullptr) {
    std::perror("mkdtemp");
    return 2;
  }
  const int n_lo = 5, n_hi = quick ? 6 : 8;
  if (cubes_per_sample > 0) {
    std::printf("pipeline_bench: field %s, 3D, epsilon searched per size for |C| = %g * "
                "samples\n", std::string(SyntheticKindName(kind)).c_str(), cubes_per_sample);
  } else {
    std::printf("pipeline_bench: field %s, 3D, epsilon = %g * range * 4^(5-N)\n",
                std::string(SyntheticKindName(kind)).c_str(), eps_factor);
  }
  std::vector<SizeState> sizes;
  for (int N = n_lo; N <= n_hi; ++N) {
    sizes.push_back(Prepare(kind, N, eps_factor, cubes_per_sample, dir));
  }
  const int cold_repeats = quick ? 1 : 3;
  MeasureColdInChildren(sizes, cold_repeats);
  MeasureStagesInRounds(sizes, quick ? 2 : 4, 0.05);
  std::vector<Row> rows;
  for (SizeState& st : sizes) {
    unlink(st.path.c_str());
    rows.push_back(st.row);
    const Row& r = rows.back();
    std::printf(
        "N=%d %lld^3 samples: eps %.3g, |C| %lld -> %lld balanced (%.3f per sample), "
        "tets Sigma_h %lld, "
        "Sigma_p %lld, Sigma_d %lld, isosurface %lld triangles, max cube error %.3g%% of range\n",
        r.N, static_cast<long long>((int64_t{1} << r.N) + 1), r.eps,
        static_cast<long long>(r.cubes), static_cast<long long>(r.balanced),
        double(r.balanced) / double(r.samples), static_cast<long long>(r.tets_h),
        static_cast<long long>(r.tets_p),
        static_cast<long long>(r.tets_d), static_cast<long long>(r.iso_triangles),
        100 * r.max_error_fraction);
  }
  rmdir(dir);

  PrintTable("warm: CPU seconds of the repeated runs (mean of the fastest round)", rows,
             &Row::seconds);
  const std::string cold_title = "cold: CPU seconds of one run in a fresh child process (the "
                                 "fastest of " + std::to_string(cold_repeats) + ")";
  PrintTable(cold_title.c_str(), rows, &Row::cold);
  const double warm = PerSampleSpread(rows, &Row::seconds);
  const double cold = PerSampleSpread(rows, &Row::cold);
  std::printf("\ntime per sample, whole pipeline, max/min over %d sizes: warm %.2f, cold %.2f "
              "(goal <= 1.30: warm %s, cold %s)\n",
              static_cast<int>(rows.size()), warm, cold, bench::PassFail(warm <= 1.30),
              bench::PassFail(cold <= 1.30));
  // The kernel (tick accounting, 250 Hz here) keeps the CPU time exact
  // but splits it into user and system time by 4 ms tick samples, so one
  // run's split means little below a few tenths of a second.
  constexpr double kSplitMin = 0.2;
  std::printf("cold, user time only (without the kernel's fresh pages), ns/sample, for runs "
              "of at least %.1f CPU s:", kSplitMin);
  std::vector<Row> long_rows;
  for (const Row& r : rows) {
    if (Total(r, &Row::cold) < kSplitMin) continue;
    std::printf("%s %lld: %.1f", long_rows.empty() ? "" : ",", static_cast<long long>(r.samples),
                Total(r, &Row::cold_user) / r.samples * 1e9);
    long_rows.push_back(r);
  }
  if (long_rows.size() >= 2) {
    std::printf(" (max/min %.2f)", PerSampleSpread(long_rows, &Row::cold_user));
  }
  std::printf("\n");
  std::printf("Sigma_p build time / Sigma_h build time, warm: ");
  for (const Row& r : rows) {
    std::printf("%s%.2f", &r == &rows[0] ? "" : ", ", r.seconds[5] / r.seconds[4]);
  }
  std::printf("; cold: ");
  for (const Row& r : rows) {
    std::printf("%s%.2f", &r == &rows[0] ? "" : ", ", r.cold[5] / r.cold[4]);
  }
  std::printf("\n");
  return 0;
}
