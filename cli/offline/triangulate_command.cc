// diamesh triangulate --in IN.cubes --out OUT.simplices [--vtu OUT.vtu]
//                     [--no-balance] [--json]
//
// An input .diamonds file (magic "DIAMONDS" or that extension) is already
// a triangulation: it is decoded as by decode, and --no-balance is ignored.
#include <algorithm>
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "cli/commands.h"
#include "cli/file_io.h"
#include "cli/progress.h"
#include "cli/resource_limits.h"
#include "core/bisection/triangulate.h"
#include "core/cubes/balance.h"
#include "core/cubes/size_estimate.h"
#include "core/encoding/cube_parts.h"
#include "core/encoding/diamond_encoding.h"
#include "core/validate/validate.h"
#include "fmt/core.h"

namespace diamesh::cli {
namespace {

// FindUnbalancedPair's message names cubes as "cube level L position ...";
// adds " (line N)" after each and returns the first such line (0 if none).
int64_t AddCubeLines(const CubeMesh& mesh, const std::vector<int64_t>& lines,
                     std::string& message) {
  struct Mention {
    size_t end;  // where the cube's text ends in message
    int64_t line;
  };
  std::vector<Mention> found;
  for (size_t i = 0; i < mesh.cubes.size(); ++i) {
    const std::string text = absl::StrCat("cube ", CubeToString(mesh.dim, mesh.cubes[i]));
    for (size_t at = message.find(text); at != std::string::npos;
         at = message.find(text, at + 1)) {
      const size_t end = at + text.size();
      if (end == message.size() || message[end] == ' ') found.push_back({end, lines[i]});
    }
  }
  std::sort(found.begin(), found.end(),
            [](const Mention& a, const Mention& b) { return a.end > b.end; });
  for (const Mention& m : found) {
    message.insert(m.end, absl::StrCat(" (line ", m.line, ")"));
  }
  return found.empty() ? 0 : found.back().line;
}

struct TriangulateFlags {
  std::string in;
  std::string out;
  std::string vtu;
  bool ascii = false;
  bool no_balance = false;
  bool json = false;
  uint64_t max_cells = 0;
  SliceFlags slices;
};

int RunTriangulate(const TriangulateFlags& o) {
  using Clock = std::chrono::steady_clock;
  if (absl::Status st = CheckMeshOutputPaths(o.out, o.vtu); !st.ok()) return ReportError(st);
  if (IsDiamondsPath(o.in)) {
    if (o.no_balance) {
      fmt::print(stderr,
                 "diamesh: note: '{}' is a .diamonds file, already triangulated: "
                 "decoding it; --no-balance is ignored\n",
                 o.in);
    }
    return RunDecode({o.in, o.out, o.vtu, o.ascii, o.json, o.max_cells, o.slices});
  }
  const Clock::time_point begin = Clock::now();
  StageProgress progress("triangulate");
  progress.Stage(absl::StrCat("reading ", o.in));
  std::vector<int64_t> lines;
  absl::StatusOr<CubeMesh> in = ReadCubesFile(o.in, o.no_balance ? &lines : nullptr);
  if (!in.ok()) return ReportError(in.status());
  const int d = in->dim;
  const size_t cubes_in = in->cubes.size();
  // Create the outputs first: a bad output path fails before the work.
  absl::StatusOr<MeshOutputFiles> outputs = CreateMeshOutputFiles(o.out, o.vtu, d, o.ascii, o.slices);
  if (!outputs.ok()) return ReportError(outputs.status());
  if (absl::Status st = CheckTriangulationInputFits(*in, o.max_cells, o.in);
      !st.ok()) {
    return ReportError(st);
  }
  const Clock::time_point start = Clock::now();
  progress.Stage(o.no_balance ? "checking the balance" : "balancing");
  absl::StatusOr<CubeMesh> balanced_mesh =
      EdgeBalancedCubes(std::move(*in), lines, o.in, o.no_balance);
  if (!balanced_mesh.ok()) return ReportError(balanced_mesh.status());
  CubeMesh cubes = std::move(*balanced_mesh);
  if (absl::Status st = CheckTriangulationFits(cubes, o.max_cells, o.in); !st.ok()) {
    return ReportError(st);
  }
  const Clock::time_point balanced = Clock::now();
  // The input is valid (ReadCubes) and edge-balanced (checked or made so).
  TriangulateOptions topt;
  topt.validate = false;
  // Only .diamonds to write: the records come from the cubes (EncodeCubes),
  // no simplex is made, and the vertices are not numbered (not counted).
  const bool records_only = OnlyDiamondsOutputs(*outputs);
  std::optional<SimplexMesh> mesh;
  DiamondRecords records;
  progress.Stage(records_only ? "encoding" : "triangulating");
  if (records_only) {
    absl::StatusOr<DiamondRecords> encoded = EncodeCubes(cubes, topt);
    if (!encoded.ok()) return ReportError(encoded.status());
    records = *std::move(encoded);
  } else {
    absl::StatusOr<SimplexMesh> made = Triangulate(cubes, topt);
    if (!made.ok()) return ReportError(made.status());
    mesh = *std::move(made);
  }
  const Clock::time_point done = Clock::now();
  progress.Stage("counting diamonds");
  const int64_t diamonds = mesh ? CountDiamonds(*mesh) : static_cast<int64_t>(records.size());
  const int64_t simplices = mesh ? static_cast<int64_t>(mesh->num_simplices())
                                 : CountSimplices(records, 0, records.size());
  const std::string vertices = mesh ? std::to_string(mesh->num_vertices()) : "";
  const Clock::time_point counted = Clock::now();
  progress.Stage(absl::StrCat("writing ", o.out));
  if (absl::Status st = mesh ? WriteMeshOutputFiles(*mesh, *outputs)
                             : WriteDiamondsOutputFiles(records, *outputs);
      !st.ok()) {
    return ReportError(st);
  }
  const Clock::time_point written = Clock::now();
  progress.Done();
  auto since = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
  };

  const int64_t lower = static_cast<int64_t>(cubes.cubes.size()) * Factorial(d);
  const int64_t upper = lower << d;
  const double seconds = std::chrono::duration<double>(done - start).count();
  if (o.json) {
    fmt::print(
        StatusOut(), "{{\"dim\": {}, \"cubes_in\": {}, \"cubes\": {}, \"vertices\": {}, "
        "\"simplices\": {}, \"diamonds\": {}, \"theorem51_lower\": {}, "
        "\"theorem51_upper\": {}, \"seconds\": {:.6f}, \"read_seconds\": {:.6f}, "
        "\"count_seconds\": {:.6f}, \"write_seconds\": {:.6f}}}\n",
        d, cubes_in, cubes.cubes.size(), vertices.empty() ? "null" : vertices, simplices,
        diamonds, lower, upper, seconds, since(begin, start), since(done, counted),
        since(counted, written));
    return kExitOk;
  }
  fmt::print(StatusOut(), "dim:        {}\n", d);
  fmt::print(StatusOut(), "cubes in:   {}\n", cubes_in);
  fmt::print(StatusOut(), "cubes:      {}{}\n", cubes.cubes.size(),
             o.no_balance ? " (input already edge-balanced)" : " (after edge balancing)");
  fmt::print(StatusOut(), "vertices:   {}\n",
             vertices.empty() ? "not counted (a .diamonds output numbers no vertices)" : vertices);
  fmt::print(StatusOut(), "simplices:  {}  (Theorem 5.1: |C| d! = {} <= {} <= |C| 2^d d! = {})\n",
             simplices, lower, simplices, upper);
  fmt::print(StatusOut(), "diamonds:   {}\n", diamonds);
  fmt::print(StatusOut(), "time:       {:.3f} s (balance {:.3f} s, {} {:.3f} s)\n", seconds,
             std::chrono::duration<double>(balanced - start).count(),
             records_only ? "encode from the cubes" : "triangulate",
             std::chrono::duration<double>(done - balanced).count());
  fmt::print(StatusOut(), "wrote {}{}\n", o.out, o.vtu.empty() ? "" : absl::StrCat(" and ", o.vtu));
  return kExitOk;
}

}  // namespace

absl::Status CheckTriangulationInputFits(const CubeMesh& in, uint64_t max_cells,
                                         const std::string& path) {
  const int d = in.dim;
  const CountEstimate least{SaturatingMul(in.cubes.size(), Factorial(d)),
                            CountEstimate::kAtLeast};
  return CheckCellLimit(
      absl::StrCat("triangulating '", path, "' (", in.cubes.size(), " cubes, dim ", d, ")"),
      least, "simplices", ResolveCellLimit(max_cells, SimplexBytes(d)));
}

absl::Status CheckTriangulationFits(const CubeMesh& balanced, uint64_t max_cells,
                                    const std::string& path) {
  const int d = balanced.dim;
  const CellLimit limit = ResolveCellLimit(max_cells, SimplexBytes(d));
  CountEstimate n{SimplexCountBound(d, balanced.cubes.size()), CountEstimate::kAtMost};
  if (n.count > limit.cells) {
    n = {static_cast<uint64_t>(ClosedFormSimplexCount(balanced)), CountEstimate::kExact};
  }
  return CheckCellLimit(absl::StrCat("triangulating '", path, "' (", balanced.cubes.size(),
                                     " edge-balanced cubes, dim ", d, ")"),
                        n, "simplices", limit);
}

absl::StatusOr<CubeMesh> EdgeBalancedCubes(CubeMesh in, const std::vector<int64_t>& lines,
                                           const std::string& path, bool no_balance) {
  if (!no_balance) {
    // The balancer stops once the result is over the memory limit, before
    // the output is built.
    const CellLimit limit = ResolveCellLimit(0, kBalanceBytesPerCube);
    CubeMesh out;
    const CountEstimate made = Balancer().Run(in, Connectivity::kEdge, out, limit.cells);
    if (absl::Status st = CheckCellLimit(absl::StrCat("edge-balancing '", path, "' (",
                                                      in.cubes.size(), " cubes, dim ", in.dim,
                                                      ")"),
                                         made, "cubes", limit);
        !st.ok()) {
      return st;
    }
    return out;
  }
  if (std::optional<std::string> bad = FindUnbalancedPair(in, Connectivity::kEdge)) {
    const int64_t line = lines.size() == in.cubes.size() ? AddCubeLines(in, lines, *bad) : 0;
    return absl::InvalidArgumentError(absl::StrCat(
        path, line > 0 ? absl::StrCat(":", line) : "",
        ": the mesh is not edge-balanced, as --no-balance requires: ", *bad));
  }
  return in;
}

Command AddTriangulateCommand(CLI::App& app) {
  auto o = std::make_shared<TriangulateFlags>();
  CLI::App* sub = app.add_subcommand(
      "triangulate",
      "Edge-balance a .cubes mesh and write its bisection triangulation (Algorithm 2)");
  sub->add_option("--in", o->in, "input .cubes file (a .diamonds file is decoded)")
      ->required();
  sub->add_option("--out", o->out, "output mesh, by its extension: M.simplices or M.vtu")
      ->required();
  sub->add_option("--vtu", o->vtu,
                  "also write a VTK .vtu file, with level and diamond_class cell data (dim 2 or 3)");
  sub->add_flag("--ascii", o->ascii, ".vtu files as ASCII, not zlib-compressed binary");
  AddSliceFlags(sub, o->slices);
  sub->add_flag("--no-balance", o->no_balance,
                "do not balance: an input that is not edge-balanced is an error");
  sub->add_flag("--json", o->json, "print the figures as one JSON object");
  sub->add_option("--max-cells", o->max_cells,
                  MaxCellsHelp("simplices", SimplexBytes(3),
                               absl::StrCat("that is in 3D; per simplex d=2: ", SimplexBytes(2),
                                            " bytes, d=6: ", SimplexBytes(6),
                                            "; a cube makes d! to 2^d d! simplices")));
  return {sub, [o] { return RunTriangulate(*o); }};
}

}  // namespace diamesh::cli
