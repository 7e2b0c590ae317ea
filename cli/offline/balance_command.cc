// diamesh balance --in IN.cubes --out OUT.cubes [--connect edge|face|vertex]
//                 [--json]
#include <chrono>
#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "cli/commands.h"
#include "cli/file_io.h"
#include "cli/progress.h"
#include "cli/resource_limits.h"
#include "core/cubes/balance.h"
#include "core/io/cubes_format.h"
#include "fmt/core.h"

namespace diamesh::cli {
namespace {

struct BalanceOptions {
  std::string in;
  std::string out;
  std::string connect = "edge";
  uint64_t max_cells = 0;
  bool json = false;
};

int RunBalance(const BalanceOptions& o) {
  const std::optional<Connectivity> connect = ParseConnectivity(o.connect);
  if (!connect) {
    return ReportError(absl::InvalidArgumentError(
        "--connect must be one of edge, face, vertex"));
  }
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = Clock::now();
  StageProgress progress("balance");
  progress.Stage(absl::StrCat("reading ", o.in));
  absl::StatusOr<CubeMesh> in = ReadCubesFile(o.in);
  if (!in.ok()) return ReportError(in.status());
  absl::StatusOr<std::unique_ptr<OutputFile>> out = OutputFile::Create(o.out);
  if (!out.ok()) return ReportError(out.status());
  const Clock::time_point read = Clock::now();
  // The balancer stops once the result is over the limit, before the
  // output is built.
  const CellLimit limit = ResolveCellLimit(o.max_cells, kBalanceBytesPerCube);
  CubeMesh balanced;
  progress.Stage("balancing");
  const CountEstimate made = Balancer().Run(*in, *connect, balanced, limit.cells);
  if (absl::Status st = CheckCellLimit(absl::StrCat("balancing '", o.in, "' (",
                                                    in->cubes.size(), " cubes, dim ",
                                                    in->dim, ")"),
                                       made, "cubes", limit);
      !st.ok()) {
    return ReportError(st);
  }
  const Clock::time_point done = Clock::now();
  progress.Stage(absl::StrCat("writing ", o.out));
  WriteCubes(balanced, (*out)->stream());
  if (absl::Status st = (*out)->Commit(); !st.ok()) return ReportError(st);
  progress.Done();
  const Clock::time_point written = Clock::now();
  auto seconds = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
  };
  if (o.json) {
    fmt::print(
        StatusOut(), "{{\"dim\": {}, \"connect\": \"{}\", \"cubes_in\": {}, \"cubes\": {}, "
        "\"seconds\": {:.6f}, \"read_seconds\": {:.6f}, \"write_seconds\": {:.6f}}}\n",
        in->dim, o.connect, in->cubes.size(), balanced.cubes.size(), seconds(read, done),
        seconds(start, read), seconds(done, written));
    return kExitOk;
  }
  fmt::print(StatusOut(), "cubes in:  {}\ncubes out: {} ({}-balanced)\n", in->cubes.size(),
             balanced.cubes.size(), o.connect);
  fmt::print(StatusOut(), "time:      {:.3f} s (read {:.3f} s, write {:.3f} s)\n", seconds(read, done),
             seconds(start, read), seconds(done, written));
  return kExitOk;
}

}  // namespace

Command AddBalanceCommand(CLI::App& app) {
  auto o = std::make_shared<BalanceOptions>();
  CLI::App* sub = app.add_subcommand(
      "balance", "2:1-balance a .cubes mesh (the coarsest balanced refinement)");
  sub->add_option("--in", o->in, "input .cubes file")->required();
  sub->add_option("--out", o->out, "output .cubes file")->required();
  sub->add_option("--connect", o->connect, "neighbour kind: edge, face or vertex")
      ->check(CLI::IsMember({"edge", "face", "vertex"}))
      ->capture_default_str();
  sub->add_flag("--json", o->json, "print the figures as one JSON object");
  sub->add_option("--max-cells", o->max_cells,
                  MaxCellsHelp("cubes", kBalanceBytesPerCube,
                               "the balancer counts the result before it builds it"));
  return {sub, [o] { return RunBalance(*o); }};
}

}  // namespace diamesh::cli
