// diamesh balance --in IN.cubes --out OUT.cubes [--connect edge|face|vertex]
#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "cli/commands.h"
#include "cli/file_io.h"
#include "cli/resource_limits.h"
#include "core/cubes/balance.h"
#include "core/cubes/size_estimate.h"
#include "core/io/cubes_format.h"
#include "fmt/core.h"

namespace diamesh::cli {
namespace {

struct BalanceOptions {
  std::string in;
  std::string out;
  std::string connect = "edge";
  uint64_t max_cells = 0;
};

int RunBalance(const BalanceOptions& o) {
  const std::optional<Connectivity> connect = ParseConnectivity(o.connect);
  if (!connect) {
    return ReportError(absl::InvalidArgumentError(
        "--connect must be one of edge, face, vertex"));
  }
  absl::StatusOr<CubeMesh> in = ReadCubesFile(o.in);
  if (!in.ok()) return ReportError(in.status());
  // An upper bound (every connectivity); the closer one when it is over.
  const CellLimit limit = ResolveCellLimit(o.max_cells, kBalanceBytesPerCube);
  CountEstimate estimate{BalancedCubesBound(*in), CountEstimate::kAtMost};
  if (estimate.count > limit.cells) estimate.count = BalancedCubesCloserBound(*in);
  if (absl::Status st = CheckCellLimit(absl::StrCat("balancing '", o.in, "' (",
                                                    in->cubes.size(), " cubes, dim ",
                                                    in->dim, ")"),
                                       estimate, "cubes", limit);
      !st.ok()) {
    return ReportError(st);
  }
  const CubeMesh balanced = Balance(*in, *connect);
  absl::StatusOr<std::unique_ptr<OutputFile>> out = OutputFile::Create(o.out);
  if (!out.ok()) return ReportError(out.status());
  WriteCubes(balanced, (*out)->stream());
  if (absl::Status st = (*out)->Commit(); !st.ok()) return ReportError(st);
  fmt::print("cubes in:  {}\ncubes out: {} ({}-balanced)\n", in->cubes.size(),
             balanced.cubes.size(), o.connect);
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
  sub->add_option("--max-cells", o->max_cells,
                  MaxCellsHelp("cubes", kBalanceBytesPerCube,
                               "judged on an upper bound: at most 3^d times the input's "
                               "split cubes per level"));
  return {sub, [o] { return RunBalance(*o); }};
}

}  // namespace diamesh::cli
