// diamesh generate --dim D --kind uniform|sphere|point|random --level L
//                  [--seed S] [--max-cells N] --out OUT.cubes
#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "cli/commands.h"
#include "cli/file_io.h"
#include "cli/progress.h"
#include "cli/resource_limits.h"
#include "core/cubes/cube_mesh_generators.h"
#include "core/cubes/size_estimate.h"
#include "core/io/cubes_format.h"
#include "fmt/core.h"

namespace diamesh::cli {
namespace {

struct GenerateOptions {
  int dim = 0;
  std::string kind;
  int level = 0;
  uint64_t seed = 1;
  uint64_t max_cells = 0;
  std::string out;
};

int RunGenerate(const GenerateOptions& o) {
  if (!IsSupportedDim(o.dim)) {
    return ReportError(absl::InvalidArgumentError(
        absl::StrCat("--dim ", o.dim, " is outside the supported range [", kMinDim,
                     ", ", kMaxDim, "]")));
  }
  const std::optional<GeneratorKind> kind = ParseGeneratorKind(o.kind);
  if (!kind) {
    return ReportError(absl::InvalidArgumentError(
        absl::StrCat("--kind '", o.kind, "' is not one of uniform, sphere, point, random")));
  }
  if (o.level < 0 || o.level > MaxLevel(o.dim)) {
    return ReportError(absl::InvalidArgumentError(
        absl::StrCat("--level ", o.level, " is outside [0, ", MaxLevel(o.dim),
                     "], the supported range for dim ", o.dim)));
  }
  // Refuse what cannot fit before making any of it. An upper bound over the
  // limit is settled by a lower bound over it, or else by counting (no cube
  // stored), which stops past the limit.
  const CellLimit limit = ResolveCellLimit(o.max_cells, kGenerateBytesPerCube);
  CountEstimate estimate = EstimateGeneratedCubes(o.dim, *kind, o.level, o.seed);
  if (estimate.kind != CountEstimate::kExact && estimate.count > limit.cells) {
    const uint64_t at_least = GeneratedCubesLowerBound(o.dim, *kind, o.level, o.seed);
    if (at_least > limit.cells) {
      estimate = {at_least, CountEstimate::kAtLeast};
    } else {
      const uint64_t n = CountGeneratedCubes(o.dim, *kind, o.level, o.seed, limit.cells);
      estimate = {n, n > limit.cells ? CountEstimate::kAtLeast : CountEstimate::kExact};
    }
  }
  if (absl::Status st = CheckCellLimit(absl::StrCat("generate --dim ", o.dim, " --kind ",
                                                    o.kind, " --level ", o.level),
                                       estimate, "cubes", limit);
      !st.ok()) {
    return ReportError(st);
  }
  StageProgress progress("generate");
  progress.Stage("generating cubes");
  absl::StatusOr<CubeMesh> mesh = GenerateCubeMesh(o.dim, *kind, o.level, o.seed);
  if (!mesh.ok()) return ReportError(mesh.status());
  absl::StatusOr<std::unique_ptr<OutputFile>> out = OutputFile::Create(o.out);
  if (!out.ok()) return ReportError(out.status());
  progress.Stage(absl::StrCat("writing ", o.out));
  WriteCubes(*mesh, (*out)->stream());
  if (absl::Status st = (*out)->Commit(); !st.ok()) return ReportError(st);
  progress.Done();
  fmt::print(StatusOut(), "generated {} cubes (dim {}, kind {}, level {}, seed {}) into {}\n",
             mesh->cubes.size(), o.dim, o.kind, o.level, o.seed, o.out);
  return kExitOk;
}

// "uniform levels that fit: d=2 <= 13, ...", for the help.
std::string UniformLevelsThatFit() {
  const uint64_t cells = ResolveCellLimit(0, kGenerateBytesPerCube).cells;
  std::string s = "the finest uniform level that fits:";
  for (int d = kMinDim; d <= kMaxDim; ++d) {
    int l = 0;
    while (l < MaxLevel(d) && EstimateGeneratedCubes(d, GeneratorKind::kUniform, l + 1).count <=
                                  cells) {
      ++l;
    }
    absl::StrAppend(&s, d > kMinDim ? "," : "", " d=", d, ": ", l);
  }
  return s;
}

}  // namespace

Command AddGenerateCommand(CLI::App& app) {
  auto o = std::make_shared<GenerateOptions>();
  CLI::App* sub = app.add_subcommand(
      "generate", "Generate a nested hypercubic mesh (not balanced) as .cubes");
  sub->add_option("--dim", o->dim, "dimension D, 2..6")->required();
  sub->add_option("--kind", o->kind, "uniform, sphere, point or random")
      ->required()
      ->check(CLI::IsMember({"uniform", "sphere", "point", "random"}));
  sub->add_option("--level", o->level,
                  "finest level, 0..MaxLevel(D) (D=2: 30, 3: 19, 4: 14, 5: 10, 6: 8); uniform "
                  "makes 2^(D L) cubes, see --max-cells for what fits")
      ->required();
  sub->add_option("--seed", o->seed, "seed for random and point")->capture_default_str();
  sub->add_option("--max-cells", o->max_cells,
                  MaxCellsHelp("cubes", kGenerateBytesPerCube, UniformLevelsThatFit()));
  sub->add_option("--out", o->out, "output .cubes file")->required();
  return {sub, [o] { return RunGenerate(*o); }};
}

}  // namespace diamesh::cli
