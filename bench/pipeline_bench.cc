// The Section 6 pipeline, stage by stage, on synthetic 3D volumes of
// 33^3 to 257^3 samples (vertex grids of level N = 5 to 8).
//
//   pipeline_bench [--quick] [--field marschner-lobb|hydrogen|sphere|torus]
//                  [--eps E]
//
// Stages, each timed on its own:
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
// same mesh at every resolution and measure only the read.) It prints the
// CPU nanoseconds per sample of every stage and of the whole pipeline, warm
// (memory reused) and cold (first run), the
// largest over the smallest per-sample time across sizes (goal: within
// 1.3), and the ratio of Sigma_p's build time to Sigma_h's.
#include <malloc.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "bench/bench_util.h"
#include "core/balance.h"
#include "core/diamond_encoding.h"
#include "core/error_refinement.h"
#include "core/field_interpolation.h"
#include "core/interpolation_error.h"
#include "core/isosurface.h"
#include "core/plantinga_vegter.h"
#include "core/synthetic_fields.h"
#include "core/triangulate.h"
#include "core/volume_reader.h"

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
  double cold[kStages] = {};     // first-run CPU seconds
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

// Runs f reps times; [out] cold: the CPU seconds of the first run (fresh
// pages), [out] warm: the fewest of the others (memory reused; the first
// when reps == 1). Returns the last run's result.
template <typename F>
auto Timed(int reps, double* cold, double* warm, F&& f) {
  decltype(f()) result;
  *warm = 1e300;
  for (int r = 0; r < reps; ++r) {
    result = {};  // free the previous run's result outside the timing
    const double t0 = CpuSeconds();
    result = f();
    const double t = CpuSeconds() - t0;
    if (r == 0) *cold = t;
    if (r > 0 || reps == 1) *warm = std::min(*warm, t);
  }
  return result;
}

Row RunSize(SyntheticKind kind, int N, double eps_factor, const std::string& dir) {
  Row row;
  row.N = N;
  const ScalarField synthetic = ValueOrDie(SampleSynthetic(kind, 3, N), "SampleSynthetic");
  row.samples = synthetic.SampleCount();
  const std::string path = dir + "/volume_" + std::to_string(N) + ".raw";
  {
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(synthetic.values.data()),
              static_cast<std::streamsize>(synthetic.values.size() * sizeof(float)));
    if (!out) {
      std::fprintf(stderr, "cannot write %s\n", path.c_str());
      std::exit(2);
    }
  }
  // Every size runs at least twice, so that each has a warm figure; small
  // ones more often, as they take milliseconds.
  const int reps = N <= 6 ? 6 : N == 7 ? 3 : 2;
  double* t = row.seconds;
  double* c = row.cold;

  RawVolumeSpec spec;
  const int64_t side = (int64_t{1} << N) + 1;
  spec.dims = {side, side, side};
  spec.type = SampleType::kFloat32;
  const ScalarField field = Timed(reps, &c[0], &t[0], [&] {
    std::ifstream in(path, std::ios::binary);
    return ValueOrDie(ReadRawVolume(in, path, spec), "ReadRawVolume");
  });
  unlink(path.c_str());
  if (field.values != synthetic.values) {
    std::fprintf(stderr, "N=%d: the volume read back differs from the one written\n", N);
    std::exit(2);
  }
  const ValueRange range = field.range();
  row.eps = eps_factor * range.span() * std::pow(4.0, 5 - N);

  const CubeMesh refined = Timed(reps, &c[1], &t[1], [&] {
    return ValueOrDie(RefineCubesByError(field, N, row.eps), "RefineCubesByError");
  });
  row.cubes = static_cast<int64_t>(refined.cubes.size());
  const CubeMesh cubes = Timed(reps, &c[2], &t[2], [&] { return Balance(refined, Connectivity::kEdge); });
  row.balanced = static_cast<int64_t>(cubes.cubes.size());
  const double max_error = Timed(reps, &c[3], &t[3], [&] {
    double m = 0;
    for (const Cube& c : cubes.cubes) m = std::max(m, CubeError(field, N, c));
    return m;
  });
  row.max_error_fraction = ErrorFraction(max_error, range);

  TriangulateOptions topt;
  topt.validate = false;  // balanced above
  topt.cell_data = false;
  // One Triangulator for all runs, as a pipeline over many volumes keeps
  // it: its scratch is 2 MiB-aligned huge-page memory, which the heap
  // would otherwise hand back and fault in afresh on every call.
  Triangulator triangulator;
  const SimplexMesh sigma_h = Timed(reps, &c[4], &t[4], [&] {
    SimplexMesh m;
    bench::CheckOk(triangulator.Run(cubes, topt, m), "Triangulate");
    return m;
  });
  row.tets_h = static_cast<int64_t>(sigma_h.num_simplices());
  const SimplexMesh sigma_p = Timed(reps, &c[5], &t[5], [&] {
    return ValueOrDie(TriangulatePlantingaVegter(cubes), "TriangulatePlantingaVegter");
  });
  row.tets_p = static_cast<int64_t>(sigma_p.num_simplices());
  const SimplexMesh sigma_d = Timed(reps, &c[6], &t[6], [&] {
    const DiamondHierarchy h =
        ValueOrDie(RefineDiamondsByError(field, N, row.eps), "RefineDiamondsByError");
    return DecodeToMesh(h.Encode());
  });
  row.tets_d = static_cast<int64_t>(sigma_d.num_simplices());
  const double iso = 0.5 * (double{range.min} + double{range.max});
  const TriangleMesh surface = Timed(reps, &c[7], &t[7], [&] {
    const std::vector<float> values = FieldAtVertices(field, N, sigma_h);
    return ValueOrDie(ExtractIsosurface(sigma_h, values, iso), "ExtractIsosurface");
  });
  row.iso_triangles = static_cast<int64_t>(surface.num_cells());
  return row;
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
  const bool quick = bench::HasFlag(argc, argv, "--quick");
  // Keep freed memory in the heap (no mmap, no trim), so that a repeated
  // stage reuses its pages: the warm figures then measure the algorithms,
  // not this VM's page faults, which cost about 11 us per 4 KiB page.
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, -1);
  SyntheticKind kind = SyntheticKind::kMarschnerLobb;
  double eps_factor = 0.02;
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
  std::printf("pipeline_bench: field %s, 3D, epsilon = %g * range * 4^(5-N)\n",
              std::string(SyntheticKindName(kind)).c_str(), eps_factor);
  std::vector<Row> rows;
  for (int N = n_lo; N <= n_hi; ++N) {
    rows.push_back(RunSize(kind, N, eps_factor, dir));
    const Row& r = rows.back();
    std::printf(
        "N=%d %lld^3 samples: eps %.3g, |C| %lld -> %lld balanced, tets Sigma_h %lld, "
        "Sigma_p %lld, Sigma_d %lld, isosurface %lld triangles, max cube error %.3g%% of range\n",
        r.N, static_cast<long long>((int64_t{1} << r.N) + 1), r.eps,
        static_cast<long long>(r.cubes), static_cast<long long>(r.balanced),
        static_cast<long long>(r.tets_h), static_cast<long long>(r.tets_p),
        static_cast<long long>(r.tets_d), static_cast<long long>(r.iso_triangles),
        100 * r.max_error_fraction);
    std::fflush(stdout);
  }
  rmdir(dir);

  PrintTable("warm: fewest CPU seconds of the repeated runs", rows, &Row::seconds);
  PrintTable("cold: CPU seconds of the first run (fresh pages)", rows, &Row::cold);
  const double warm = PerSampleSpread(rows, &Row::seconds);
  const double cold = PerSampleSpread(rows, &Row::cold);
  std::printf("\ntime per sample, whole pipeline, max/min over %d sizes: warm %.2f, cold %.2f "
              "(goal <= 1.30: warm %s, cold %s)\n",
              static_cast<int>(rows.size()), warm, cold, bench::PassFail(warm <= 1.30),
              bench::PassFail(cold <= 1.30));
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
