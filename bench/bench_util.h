// Helpers shared by the benchmark programs: timing, memory figures, mesh
// inputs, and running a measurement in a fresh child process.
#ifndef DIAMESH_BENCH_BENCH_UTIL_H_
#define DIAMESH_BENCH_BENCH_UTIL_H_

#include <malloc.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "core/cubes/balance.h"
#include "core/cubes/cube_mesh_generators.h"
#include "core/grid/cube_mesh.h"

namespace diamesh::bench {

using Clock = std::chrono::steady_clock;

inline double SecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Runs f() `reps` times and returns the smallest wall time in seconds.
// f may do untimed set-up by returning the seconds it wants counted; a
// callable returning void is timed whole.
template <typename F>
double MinSeconds(int reps, F&& f) {
  double best = std::numeric_limits<double>::infinity();
  for (int r = 0; r < reps; ++r) {
    if constexpr (std::is_void_v<decltype(f())>) {
      const auto t0 = Clock::now();
      f();
      best = std::min(best, SecondsSince(t0));
    } else {
      best = std::min(best, static_cast<double>(f()));
    }
  }
  return best;
}

// Keeps the optimiser from dropping a computation whose result is unused.
template <typename T>
inline void DoNotOptimize(const T& value) {
  asm volatile("" : : "r,m"(value) : "memory");
}

inline void CheckOk(const absl::Status& st, std::string_view what) {
  if (!st.ok()) {
    std::fprintf(stderr, "%.*s: %s\n", static_cast<int>(what.size()), what.data(),
                 st.ToString().c_str());
    std::exit(2);
  }
}

template <typename T>
T ValueOrDie(absl::StatusOr<T> v, std::string_view what) {
  if (!v.ok()) {
    std::fprintf(stderr, "%.*s: %s\n", static_cast<int>(what.size()),
                 what.data(), v.status().ToString().c_str());
    std::exit(2);
  }
  return *std::move(v);
}

// The edge-balanced sphere mesh of the given dimension and level.
inline CubeMesh BalancedSphere(int d, int level) {
  return Balance(ValueOrDie(GenerateCubeMesh(d, GeneratorKind::kSphere, level),
                            "GenerateCubeMesh"),
                 Connectivity::kEdge);
}

// The scaling family: the 3D mesh refined to the level around two
// concentric spheres (radii 3/8 and 1/4), edge-balanced when `balanced`.
// Levels 5 to 10 give 1.0e4 to 1.17e7 balanced cubes, spanning the 10^4 to
// 10^7 of the scaling goals.
inline CubeMesh ShellsMesh(int level, bool balanced) {
  CubeMesh m = ValueOrDie(RefineWhile(3, level, [](const Cube& c) {
                            return CubeMeetsSphere(3, c, 0.375) || CubeMeetsSphere(3, c, 0.25);
                          }), "RefineWhile");
  return balanced ? Balance(m, Connectivity::kEdge) : m;
}

// The scaling family with a fixed mix of cubes: `tiles` copies of the
// unbalanced ShellsMesh(base_level), each in one cell of the level-k grid
// (k the least with 8^k >= tiles), the first `tiles` cells in Morton order;
// the other cells stay single cubes; then edge-balanced when `balanced`.
// ShellsMesh's levels also change its mix (level 5, 1.0e4 cubes, has 9.34
// simplices per cube, the larger levels 10.6 to 10.8); copies of one
// pattern change only the size (9.34 to 9.37 simplices per cube), which
// is what a scaling goal asks about.
// [in] tiles in [1, 8^k] with base_level + k <= MaxLevel(3).
inline CubeMesh TiledShellsMesh(int tiles, bool balanced, int base_level = 5) {
  const CubeMesh base = ShellsMesh(base_level, false);
  int k = 0;
  while ((int64_t{1} << (3 * k)) < tiles) ++k;
  CubeMesh m;
  m.dim = 3;
  for (int64_t t = 0; t < (int64_t{1} << (3 * k)); ++t) {
    const Point box = MortonDecode(3, k, static_cast<uint64_t>(t));
    if (t >= tiles) {
      m.cubes.push_back(Cube{k, box});
      continue;
    }
    for (const Cube& c : base.cubes) {
      Cube placed{c.level + k, c.pos};
      for (int a = 0; a < 3; ++a) placed.pos[a] += box[a] << c.level;
      m.cubes.push_back(placed);
    }
  }
  return balanced ? Balance(m, Connectivity::kEdge) : m;
}

// The mesh families of the scaling sections, each from about 10^4 to 10^7
// cubes (--quick: a few thousand at most).
struct ScalingFamily {
  const char* name;   // for the tables
  const char* param;  // the name of the size parameter
  std::vector<int> params;
  std::function<CubeMesh(int param, bool balanced)> make;
};

inline std::vector<ScalingFamily> ScalingFamilies(bool quick) {
  std::vector<ScalingFamily> f;
  f.push_back({"two spheres refined to a level (ShellsMesh)", "level",
               quick ? std::vector<int>{3, 4, 5, 6} : std::vector<int>{5, 6, 7, 8, 9, 10},
               [](int level, bool balanced) { return ShellsMesh(level, balanced); }});
  const int base = quick ? 3 : 5;
  f.push_back({quick ? "copies of ShellsMesh(3) (TiledShellsMesh)"
                     : "copies of ShellsMesh(5) (TiledShellsMesh)",
               "tiles",
               quick ? std::vector<int>{1, 4, 16, 64} : std::vector<int>{1, 4, 16, 64, 256, 1000},
               [base](int tiles, bool balanced) {
                 return TiledShellsMesh(tiles, balanced, base);
               }});
  return f;
}

// A field of /proc/self/status (or of the status file at path) in bytes
// ("VmRSS", "VmHWM"), or -1.
inline long long ProcStatusBytes(const char* field, const char* path = "/proc/self/status") {
  std::ifstream in(path);
  std::string line;
  const size_t n = std::strlen(field);
  while (std::getline(in, line)) {
    if (line.compare(0, n, field) == 0 && line.size() > n && line[n] == ':') {
      return std::atoll(line.c_str() + n + 1) * 1024;
    }
  }
  return -1;
}

// Resets VmHWM (the peak RSS) to the current RSS, of this process or of
// the one whose clear_refs is at path. Returns false when the kernel does
// not allow it.
inline bool ResetPeakRss(const char* path = "/proc/self/clear_refs") {
  std::ofstream out(path);
  out << "5";
  out.flush();
  return static_cast<bool>(out);
}

// Runs f() in a forked child (a fresh heap: the parent's freed memory does
// not hide the child's peak) and returns the doubles it produces. Exits on a
// child failure.
template <typename F>
std::vector<double> RunInChild(F&& f) {
  int fds[2];
  if (pipe(fds) != 0) {
    std::perror("pipe");
    std::exit(2);
  }
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid < 0) {
    std::perror("fork");
    std::exit(2);
  }
  if (pid == 0) {
    close(fds[0]);
    const std::vector<double> v = f();
    const size_t n = v.size();
    bool ok = write(fds[1], &n, sizeof n) == sizeof n;
    ok = ok && write(fds[1], v.data(), n * sizeof(double)) ==
                   static_cast<ssize_t>(n * sizeof(double));
    close(fds[1]);
    std::fflush(stdout);
    _exit(ok ? 0 : 1);
  }
  close(fds[1]);
  size_t n = 0;
  std::vector<double> v;
  if (read(fds[0], &n, sizeof n) == sizeof n) {
    v.resize(n);
    size_t got = 0;
    while (got < n * sizeof(double)) {
      const ssize_t r =
          read(fds[0], reinterpret_cast<char*>(v.data()) + got, n * sizeof(double) - got);
      if (r <= 0) break;
      got += static_cast<size_t>(r);
    }
    if (got != n * sizeof(double)) v.clear();
  }
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || v.empty()) {
    std::fprintf(stderr, "measurement child failed (status %d)\n", status);
    std::exit(2);
  }
  return v;
}

// As RunInChild, but the child first empties the heap it inherits
// (malloc_trim), so that f meets fresh pages and no memory of this
// process's earlier runs, as a one-off process does.
template <typename F>
std::vector<double> RunInFreshChild(F&& f) {
  return RunInChild([&] {
    malloc_trim(0);
    return f();
  });
}

inline bool HasFlag(int argc, char** argv, std::string_view flag) {
  for (int i = 1; i < argc; ++i) {
    if (flag == argv[i]) return true;
  }
  return false;
}

// --help or -h: prints usage (the benchmark's header comment) and exits 0,
// before any work.
inline void ExitOnHelp(int argc, char** argv, const char* usage) {
  if (HasFlag(argc, argv, "--help") || HasFlag(argc, argv, "-h")) {
    std::fputs(usage, stdout);
    std::exit(0);
  }
}

// The value of "--name N" as an integer in [lo, hi], or `fallback` when the
// flag is absent; exits with a message when it is malformed.
inline int IntFlag(int argc, char** argv, std::string_view flag, int fallback, int lo, int hi) {
  for (int i = 1; i < argc; ++i) {
    if (flag != argv[i]) continue;
    char* end = nullptr;
    const long v = i + 1 < argc ? std::strtol(argv[i + 1], &end, 10) : 0;
    if (i + 1 >= argc || *end != '\0' || end == argv[i + 1] || v < lo || v > hi) {
      std::fprintf(stderr, "%.*s takes an integer in [%d, %d]\n",
                   static_cast<int>(flag.size()), flag.data(), lo, hi);
      std::exit(2);
    }
    return static_cast<int>(v);
  }
  return fallback;
}

inline const char* PassFail(bool ok) { return ok ? "PASS" : "FAIL"; }

// Wall, user and system time and minor page faults of one call.
struct RunStats {
  double wall = std::numeric_limits<double>::infinity();
  double user = 0, sys = 0;
  long minor_faults = 0;
};

inline double TvSeconds(const timeval& tv) { return tv.tv_sec + tv.tv_usec * 1e-6; }

template <typename F>
RunStats Measure(F&& f) {
  rusage r0, r1;
  getrusage(RUSAGE_SELF, &r0);
  const auto t0 = Clock::now();
  f();
  RunStats s;
  s.wall = SecondsSince(t0);
  getrusage(RUSAGE_SELF, &r1);
  s.user = TvSeconds(r1.ru_utime) - TvSeconds(r0.ru_utime);
  s.sys = TvSeconds(r1.ru_stime) - TvSeconds(r0.ru_stime);
  s.minor_faults = r1.ru_minflt - r0.ru_minflt;
  return s;
}

// One size's measurement for MeasureInRounds: run() is timed, untimed()
// runs before it (e.g. to free the previous result). A fresh_process job
// runs once per round, in a forked child (FreshProcessRun).
struct TimedJob {
  std::function<void()> run;
  std::function<void()> untimed = [] {};
  bool fresh_process = false;
};

// The mean of one job's runs, run for at least min_round seconds (and at
// least once), after one untimed run. That run takes the write faults a
// fork leaves behind: after FreshProcessRun's fork every page of this
// process is copy-on-write, so the first write to each page of a warm
// buffer faults even once the child is gone (measured, tiles 16: 1335
// faults and 1.74x the time of the next run).
inline RunStats MeanOfRuns(const TimedJob& job, double min_round) {
  job.untimed();
  job.run();
  RunStats sum{0, 0, 0, 0};
  long runs = 0;
  do {
    job.untimed();
    const RunStats s = Measure(job.run);
    sum.wall += s.wall;
    sum.user += s.user;
    sum.sys += s.sys;
    sum.minor_faults += s.minor_faults;
    ++runs;
  } while (sum.wall < min_round);
  return {sum.wall / runs, sum.user / runs, sum.sys / runs, sum.minor_faults / runs};
}

// One run in a fresh child (RunInFreshChild), at any size. (Runs in one
// process get recycled heap memory below glibc's mmap threshold and fresh
// pages above it, which favours the small sizes.) One run, not min_round seconds of
// them: each fork copies the page tables of this process, whose warm
// state takes gigabytes, and hundreds of forks per round for the small
// sizes cost minutes of system time (measured: 4.4 of balance_bench's 5
// minutes) and disturbed the warm runs beside them.
inline RunStats FreshProcessRun(const TimedJob& job) {
  const std::vector<double> v = RunInFreshChild([&] {
    job.untimed();
    const RunStats s = Measure(job.run);
    return std::vector<double>{s.wall, s.user, s.sys, static_cast<double>(s.minor_faults)};
  });
  return {v[0], v[1], v[2], static_cast<long>(v[3])};
}

// A job's figure for one round: MeanOfRuns, or one FreshProcessRun.
inline RunStats MeasureJobRound(const TimedJob& job, double min_round) {
  return job.fresh_process ? FreshProcessRun(job) : MeanOfRuns(job, min_round);
}

// What MeasureInRounds gives per job.
struct RoundFigures {
  RunStats best;  // the fastest round's mean run
  // The median over the rounds of this job's mean time over its reference
  // job's, measured right after it in the same round (1 for a reference).
  double ratio_to_reference = 1;
};

// Measures the jobs round-robin: `rounds` times over all jobs, each for
// at least min_round seconds per round (MeasureJobRound). On a shared machine a
// burst of other load then slows one round of every size rather than all
// runs of one size, and every size gets `rounds` samples of equal weight
// (the fastest of single runs would favour the small sizes, whose hundreds
// of short runs include some that no other load touched). The machine's
// speed also drifts over the seconds a round takes; the ratio to a
// reference measured right after each job cancels that drift.
// [in] reference: per job, the index of its reference job (itself for none).
inline std::vector<RoundFigures> MeasureInRounds(const std::vector<TimedJob>& jobs,
                                                 const std::vector<size_t>& reference,
                                                 int rounds, double min_round = 0.1) {
  std::vector<RoundFigures> out(jobs.size());
  std::vector<std::vector<double>> ratios(jobs.size());
  for (int r = 0; r < rounds; ++r) {
    for (size_t j = 0; j < jobs.size(); ++j) {
      const RunStats mean = MeasureJobRound(jobs[j], min_round);
      if (mean.wall < out[j].best.wall) out[j].best = mean;
      if (reference[j] != j) {
        ratios[j].push_back(mean.wall / MeasureJobRound(jobs[reference[j]], min_round).wall);
      }
    }
  }
  for (size_t j = 0; j < jobs.size(); ++j) {
    std::vector<double>& v = ratios[j];
    if (v.empty()) continue;
    std::sort(v.begin(), v.end());
    const size_t m = v.size() / 2;
    out[j].ratio_to_reference = v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
  }
  return out;
}

// The cost of first touching fresh anonymous 4 KiB pages (no huge-page
// advice), min of 3 runs over 64 MiB: page faults dominate large outputs on
// some virtual machines.
inline double FirstTouchMicrosPerPage() {
  constexpr size_t kBytes = size_t{64} << 20, kPage = 4096;
  double best = std::numeric_limits<double>::infinity();
  for (int r = 0; r < 3; ++r) {
    void* m = mmap(nullptr, kBytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (m == MAP_FAILED) return -1;
    volatile char* p = static_cast<char*>(m);
    const auto t0 = Clock::now();
    for (size_t i = 0; i < kBytes; i += kPage) p[i] = 1;
    best = std::min(best, SecondsSince(t0));
    munmap(m, kBytes);
  }
  return best / (kBytes / kPage) * 1e6;
}

// One row of a scaling table.
struct ScalingRow {
  int param;  // the family's size parameter
  size_t cubes;
  RunStats run;        // the fastest round's mean run
  size_t outputs = 0;  // output items (simplices), when they are to be shown
  // Median over rounds of this size's time over the first row's, measured
  // right after it (1 for the first row).
  double ratio_to_first = 1;
};

// Prints the time per cube of each row, and the spread max/min, of the
// fastest rounds and of the paired ratios, each against `limit`. With
// outputs, also the outputs per cube and the time per output: a mesh
// family whose cubes carry more output at some sizes than at others shows
// it there.
inline void PrintScaling(const char* what, const ScalingFamily& family,
                         const std::vector<ScalingRow>& rows, double limit) {
  std::printf("%s scaling (3D, %s, balanced for edges; fastest round):\n", what, family.name);
  std::printf("  %5s %10s %10s %9s %8s %8s %12s %12s %9s\n", family.param, "cubes", "seconds",
              "ns/cube", "user s", "sys s", "cpu ns/cube", "faults/cube", "paired");
  double lo = std::numeric_limits<double>::infinity(), hi = 0;
  double cpu_lo = lo, cpu_hi = 0, user_lo = lo, user_hi = 0;
  int cpu_first = -1, cpu_last = -1;
  double out_lo = lo, out_hi = 0, pair_lo = lo, pair_hi = 0;
  for (const ScalingRow& r : rows) {
    // Per cube, relative to the first row's per-cube time in the same round.
    const double paired = r.ratio_to_first * static_cast<double>(rows[0].cubes) /
                          static_cast<double>(r.cubes);
    pair_lo = std::min(pair_lo, paired);
    pair_hi = std::max(pair_hi, paired);
    const double ns = r.run.wall / static_cast<double>(r.cubes) * 1e9;
    const double cpu_ns = (r.run.user + r.run.sys) / static_cast<double>(r.cubes) * 1e9;
    lo = std::min(lo, ns);
    hi = std::max(hi, ns);
    // getrusage counts in ticks of 1 ms or more: CPU time of short runs is
    // too coarse to compare.
    if (r.run.user + r.run.sys >= 0.02) {
      cpu_lo = std::min(cpu_lo, cpu_ns);
      cpu_hi = std::max(cpu_hi, cpu_ns);
      const double user_ns = r.run.user / static_cast<double>(r.cubes) * 1e9;
      user_lo = std::min(user_lo, user_ns);
      user_hi = std::max(user_hi, user_ns);
      if (cpu_first < 0) cpu_first = r.param;
      cpu_last = r.param;
    }
    std::printf("  %5d %10zu %10.6f %9.1f %8.3f %8.3f %12.1f %12.4f %9.2f", r.param, r.cubes,
                r.run.wall, ns, r.run.user, r.run.sys, cpu_ns,
                static_cast<double>(r.run.minor_faults) / r.cubes, paired);
    if (r.outputs > 0) {
      const double ns_out = r.run.wall / static_cast<double>(r.outputs) * 1e9;
      out_lo = std::min(out_lo, ns_out);
      out_hi = std::max(out_hi, ns_out);
      std::printf("   %.2f simplices/cube, %.2f ns/simplex",
                  static_cast<double>(r.outputs) / r.cubes, ns_out);
    }
    std::printf("\n");
  }
  std::printf("  %s wall time per cube max/min = %.2f (target <= %.2f): %s\n", what,
              hi / lo, limit, PassFail(hi / lo <= limit));
  // The smallest size is measured right after every other size in every
  // round, so the machine's drift over a round (other tenants come and go)
  // cancels in the ratio; the noise within a pair does not.
  std::printf("  %s wall time per cube, paired with the smallest size in every round "
              "(median ratio; column 'paired'): max/min = %.2f (target <= %.2f): %s\n",
              what, pair_hi / pair_lo, limit, PassFail(pair_hi / pair_lo <= limit));
  if (out_hi > 0) {
    std::printf("  %s wall time per output simplex max/min = %.2f (for comparison; the "
                "target is per cube)\n", what, out_hi / out_lo);
  }
  if (cpu_hi > 0) {
    std::printf("  %s CPU (user+sys) time per cube max/min over %s %d-%d (runs >= "
                "0.02 s CPU; less sensitive to other load) = %.2f: %s\n",
                what, family.param, cpu_first, cpu_last, cpu_hi / cpu_lo,
                PassFail(cpu_hi / cpu_lo <= limit));
    // System time is the kernel's (and on a VM the host's) work of
    // providing fresh pages; user time is the computation's.
    std::printf("  %s user time per cube max/min over the same runs = %.2f\n", what,
                user_hi / user_lo);
  }
}

// The scaling measurement shared by the benchmarks: per size (in the
// family's order), a cold job and a warm one, all measured round-robin by
// MeasureInRounds, each cold size paired with the smallest cold one and
// each warm size with the smallest warm one. Cold jobs run in fresh
// processes (FreshProcessRun), so their results stay in the children.
// Fills [out] cold and warm, except their cubes and outputs, which the
// caller knows once the jobs have run.
inline void MeasureColdAndWarm(const ScalingFamily& family, std::vector<TimedJob> cold_jobs,
                               const std::vector<TimedJob>& warm_jobs, int rounds,
                               std::vector<ScalingRow>& cold, std::vector<ScalingRow>& warm) {
  const size_t n = cold_jobs.size();
  for (TimedJob& job : cold_jobs) job.fresh_process = true;
  std::vector<TimedJob>& jobs = cold_jobs;
  jobs.insert(jobs.end(), warm_jobs.begin(), warm_jobs.end());
  std::vector<size_t> reference(jobs.size());
  for (size_t j = 0; j < jobs.size(); ++j) reference[j] = j < n ? 0 : n;
  const std::vector<RoundFigures> fig = MeasureInRounds(jobs, reference, rounds);
  cold.clear();
  warm.clear();
  for (size_t i = 0; i < n; ++i) {
    cold.push_back({family.params[i], 0, fig[i].best, 0, fig[i].ratio_to_reference});
    warm.push_back({family.params[i], 0, fig[n + i].best, 0, fig[n + i].ratio_to_reference});
  }
}

}  // namespace diamesh::bench

#endif  // DIAMESH_BENCH_BENCH_UTIL_H_
