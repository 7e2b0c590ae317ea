// diamesh decode --in M.diamonds --out M.simplices [--vtu M.vtu] [--json]
//
// Expands a .diamonds file (either family) into an indexed .simplices mesh,
// and optionally a .vtu with the diamond_class cell data.
#include <chrono>
#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "cli/commands.h"
#include "cli/file_io.h"
#include "cli/progress.h"
#include "cli/resource_limits.h"
#include "core/cubes/size_estimate.h"
#include "core/encoding/diamond_encoding.h"
#include "core/encoding/diamond_file.h"
#include "fmt/core.h"

namespace diamesh::cli {

namespace {

const char* FamilyName(MeshFamily f) {
  return f == MeshFamily::kDiamondMesh ? "diamond mesh" : "cube triangulation";
}

}  // namespace

int RunDecode(const DecodeFlags& o) {
  using Clock = std::chrono::steady_clock;
  if (absl::Status st = CheckMeshOutputPaths(o.out, o.vtu); !st.ok()) return ReportError(st);
  StageProgress progress("decode");
  progress.Stage(absl::StrCat("reading ", o.in));
  absl::StatusOr<DiamondFile> file = ReadDiamondsFile(o.in);
  if (!file.ok()) return ReportError(file.status());
  const DiamondRecords& records = file->records;
  const int d = records.dim;
  absl::StatusOr<MeshOutputFiles> outputs = CreateMeshOutputFiles(o.out, o.vtu, d, o.ascii, o.slices);
  if (!outputs.ok()) return ReportError(outputs.status());
  outputs->family = file->family;
  // The records give the exact count before any simplex is made.
  const CountEstimate n{static_cast<uint64_t>(CountSimplices(records, 0, records.size())),
                        CountEstimate::kExact};
  if (absl::Status st = CheckCellLimit(absl::StrCat("decoding '", o.in, "' (", records.size(),
                                                    " diamonds, dim ", d, ")"),
                                       n, "simplices",
                                       ResolveCellLimit(o.max_cells, SimplexBytes(d)));
      !st.ok()) {
    return ReportError(st);
  }
  const Clock::time_point start = Clock::now();
  const SimplexMesh mesh = DecodeToMesh(records);  // records are valid (ParseDiamonds)
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();

  progress.Stage(absl::StrCat("writing ", o.out));
  if (absl::Status st = WriteMeshOutputFiles(mesh, *outputs); !st.ok()) return ReportError(st);
  progress.Done();

  if (o.json) {
    fmt::print(
        StatusOut(), "{{\"dim\": {}, \"grid\": {}, \"family\": \"{}\", \"diamonds\": {}, "
        "\"vertices\": {}, \"simplices\": {}, \"seconds\": {:.6f}}}\n",
        d, records.grid,
        file->family == MeshFamily::kDiamondMesh ? "diamond_mesh" : "cube_triangulation",
        records.size(), mesh.num_vertices(), mesh.num_simplices(), seconds);
    return kExitOk;
  }
  fmt::print(StatusOut(), "dim:        {}\n", d);
  fmt::print(StatusOut(), "grid:       {}\n", records.grid);
  fmt::print(StatusOut(), "family:     {}\n", FamilyName(file->family));
  fmt::print(StatusOut(), "diamonds:   {} (records)\n", records.size());
  fmt::print(StatusOut(), "vertices:   {}\n", mesh.num_vertices());
  fmt::print(StatusOut(), "simplices:  {}\n", mesh.num_simplices());
  fmt::print(StatusOut(), "time:       {:.3f} s (decode)\n", seconds);
  fmt::print(StatusOut(), "wrote {}{}\n", o.out, o.vtu.empty() ? "" : absl::StrCat(" and ", o.vtu));
  return kExitOk;
}

Command AddDecodeCommand(CLI::App& app) {
  auto o = std::make_shared<DecodeFlags>();
  CLI::App* sub = app.add_subcommand(
      "decode", "Expand a .diamonds encoding into a .simplices or .vtu mesh");
  sub->add_option("--in", o->in, "input .diamonds file")->required();
  sub->add_option("--out", o->out, "output mesh, by its extension: M.simplices or M.vtu")
      ->required();
  sub->add_option("--vtu", o->vtu,
                  "also write a VTK .vtu file with diamond_class cell data (dim 2 or 3)");
  sub->add_flag("--ascii", o->ascii, ".vtu files as ASCII, not zlib-compressed binary");
  AddSliceFlags(sub, o->slices);
  sub->add_flag("--json", o->json, "print the figures as one JSON object");
  sub->add_option("--max-cells", o->max_cells,
                  MaxCellsHelp("simplices", SimplexBytes(3), "that is in 3D, as triangulate"));
  return {sub, [o] { return RunDecode(*o); }};
}

}  // namespace diamesh::cli
