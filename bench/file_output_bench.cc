// Whole `diamesh triangulate` processes against their own algorithm time:
// what reading the input and writing the output add, per output format.
//
//   file_output_bench [--quick] [--reps R]
//
// A 3D sphere octree (level 9, 2.17x10^7 tetrahedra; --quick: level 6) is
// generated once into a scratch directory; then, R times (default 3) in
// rounds over the formats, `diamesh triangulate --in S.cubes --out S.EXT
// --json` runs as a child process for .simplices, .vtu (zlib-compressed
// binary) and .diamonds. Its --json gives the algorithm's seconds (balance
// and triangulation: the baseline, measured in the same process) and the
// read, count and write seconds; the process's wall time is measured
// around it. Printed per format, as medians over the R runs: the wall
// seconds, the algorithm seconds, their ratio, the bytes written and the
// share of read, count and write. Goal (issue 20): the ratio within 1.5
// for binary .vtu or .diamonds.
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench_util.h"
#include DIAMESH_BENCH_USAGE

namespace {

double Field(const std::string& json, const std::string& name) {
  const size_t at = json.find("\"" + name + "\": ");
  if (at == std::string::npos) return -1;
  return std::atof(json.c_str() + at + name.size() + 4);
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

int Run(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

}  // namespace

int main(int argc, char** argv) {
  diamesh::bench::ExitOnHelp(argc, argv, kUsage);
  const bool quick = diamesh::bench::HasFlag(argc, argv, "--quick");
  const int reps = diamesh::bench::IntFlag(argc, argv, "--reps", quick ? 1 : 3, 1, 20);
  const int level = quick ? 6 : 9;
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("file_output_bench." + std::to_string(getpid())))
          .string();
  std::filesystem::create_directories(dir);
  const std::string cli = DIAMESH_CLI;
  const std::string cubes = dir + "/s.cubes";
  if (Run("'" + cli + "' generate --dim 3 --kind sphere --level " + std::to_string(level) +
          " --out '" + cubes + "' >/dev/null") != 0) {
    std::fprintf(stderr, "file_output_bench: generate failed\n");
    return 1;
  }
  const std::vector<std::string> formats = {"simplices", "vtu", "diamonds"};
  std::map<std::string, std::vector<double>> wall, algo, read, count, write;
  std::map<std::string, long long> bytes;
  long long simplices = 0;
  for (int r = 0; r < reps; ++r) {
    for (const std::string& f : formats) {
      const std::string out = dir + "/s." + f, json = dir + "/out.json";
      const auto t0 = std::chrono::steady_clock::now();
      if (Run("'" + cli + "' triangulate --in '" + cubes + "' --out '" + out + "' --json >'" +
              json + "'") != 0) {
        std::fprintf(stderr, "file_output_bench: triangulate to .%s failed\n", f.c_str());
        return 1;
      }
      wall[f].push_back(diamesh::bench::SecondsSince(t0));
      std::stringstream text;
      text << std::ifstream(json).rdbuf();
      algo[f].push_back(Field(text.str(), "seconds"));
      read[f].push_back(Field(text.str(), "read_seconds"));
      count[f].push_back(Field(text.str(), "count_seconds"));
      write[f].push_back(Field(text.str(), "write_seconds"));
      simplices = static_cast<long long>(Field(text.str(), "simplices"));
      bytes[f] = static_cast<long long>(std::filesystem::file_size(out));
    }
  }
  std::printf("diamesh triangulate, 3D sphere octree level %d: %lld tetrahedra, median of %d\n",
              level, simplices, reps);
  std::printf("%-10s %8s %10s %7s %12s %6s %6s %6s  %s\n", "output", "wall s", "algorithm s",
              "ratio", "bytes", "read", "count", "write", "goal <= 1.5");
  bool met = false;
  for (const std::string& f : formats) {
    const double w = Median(wall[f]), a = Median(algo[f]);
    const double ratio = a > 0 ? w / a : 0;
    const bool binary = f != "simplices";
    if (binary && ratio <= 1.5) met = true;
    std::printf("%-10s %8.3f %10.3f %7.2f %12lld %5.0f%% %5.0f%% %5.0f%%  %s\n", ("." + f).c_str(),
                w, a, ratio, bytes[f], 100 * Median(read[f]) / w, 100 * Median(count[f]) / w,
                100 * Median(write[f]) / w, binary ? diamesh::bench::PassFail(ratio <= 1.5) : "-");
  }
  std::printf("goal, a binary output within 1.5x of the algorithm: %s\n",
              diamesh::bench::PassFail(met));
  std::filesystem::remove_all(dir);
  return 0;
}
