// diamesh table1 --volume F [--dims X,Y,Z --type uint8|uint16|float32]
//                [--endian little|big] [--padding clamp|zero|min]
//                (--error E [--relative] | --target-cubes N)
//                [--json] [--vtu-prefix P] [--iso V --surface-prefix P]
// diamesh table1 --synthetic sphere|torus|marschner-lobb|hydrogen
//                [--dim D] --level N (--error E [--relative] | --target-cubes N) ...
//
// The paper's Table 1 on one field: reads the volume (or samples the
// synthetic field), runs RunTable1 (experiment/table1.h, which says what the
// meshes and columns are), writes the meshes as VTU (point data value, cell
// data level) and their isosurfaces as PLY, and prints the report
// (experiment/table1_report.h).
//
// Exit status: 0, 1 when a check fails (conformity, volume, watertightness),
// 2 for bad input or flags.
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "absl/strings/str_cat.h"
#include "cli/commands.h"
#include "cli/file_io.h"
#include "cli/progress.h"
#include "core/field/field_interpolation.h"
#include "core/field/grid_sampling.h"
#include "core/field/synthetic_fields.h"
#include "core/field/volume_reader.h"
#include "core/io/vtu_writer.h"
#include "core/surface/isosurface.h"
#include "experiment/table1.h"
#include "experiment/table1_report.h"

namespace diamesh::cli {
namespace {

struct Table1Flags {
  std::string volume, dims, type, endian, padding = "clamp";
  std::string synthetic;
  int dim = 3;
  int level = -1;
  double error = -1;
  bool relative = false;
  int64_t target_cubes = 0;
  int search_iterations = 40;
  bool json = false;
  std::string vtu_prefix;
  std::optional<double> iso;
  std::string surface_prefix;
};

// The flags' own consistency, in their names; RunTable1 checks the rest.
absl::Status CheckFlags(const Table1Flags& o) {
  auto bad = [](auto... parts) { return absl::InvalidArgumentError(absl::StrCat(parts...)); };
  if (o.volume.empty() == o.synthetic.empty()) {
    return bad("give exactly one of --volume FILE and --synthetic KIND");
  }
  if ((o.error >= 0) == (o.target_cubes > 0)) {
    return bad("give exactly one of --error E (>= 0) and --target-cubes N (>= 1)");
  }
  if (o.relative && o.error < 0) return bad("--relative needs --error");
  for (const auto& [flag, path] : {std::pair{"--vtu-prefix", o.vtu_prefix},
                                   std::pair{"--surface-prefix", o.surface_prefix}}) {
    if (absl::Status st = RefuseStdio(flag, path); !st.ok()) return st;
  }
  if (o.iso.has_value() != !o.surface_prefix.empty()) {
    return bad("--iso and --surface-prefix go together");
  }
  if (o.iso && !std::isfinite(*o.iso)) return bad("--iso must be a finite number");
  if (o.search_iterations < 3) return bad("--search-iterations must be at least 3");
  if (!ParsePadding(o.padding)) {
    return bad("--padding '", o.padding, "': expected clamp, zero or min");
  }
  if (!o.type.empty() && !ParseSampleType(o.type)) {
    return bad("--type '", o.type, "': expected uint8, uint16 or float32");
  }
  if (!o.endian.empty() && !ParseEndian(o.endian)) {
    return bad("--endian '", o.endian, "': expected little or big");
  }
  if (!o.synthetic.empty()) {
    if (!ParseSyntheticKind(o.synthetic)) {
      return bad("--synthetic '", o.synthetic, "': expected one of ",
                 std::string(kSyntheticKindNames));
    }
    if (o.level < 0) return bad("--synthetic needs --level N");
    if (!IsSupportedDim(o.dim)) {
      return bad("--dim ", o.dim, " is outside [", kMinDim, ", ", kMaxDim, "]");
    }
  }
  return absl::OkStatus();
}

// [out] context: what was read, and how long it took.
absl::StatusOr<ScalarField> ReadField(const Table1Flags& o, Table1Context& context) {
  const auto t0 = std::chrono::steady_clock::now();
  absl::StatusOr<ScalarField> field;
  if (!o.synthetic.empty()) {
    const SyntheticKind kind = *ParseSyntheticKind(o.synthetic);
    field = SampleSynthetic(kind, o.dim, o.level);
    if (!field.ok()) return field.status();
    context.source = absl::StrCat("synthetic ", std::string(SyntheticKindName(kind)), " (dim ",
                                  o.dim, ")");
    context.type = "float32";
    context.volume_shape = ShapeToString(*field);
    context.volume_samples = field->SampleCount();
  } else {
    absl::StatusOr<ScalarField> volume =
        ReadVolumeFile({o.volume, o.dims, o.type, o.endian}, &context.type);
    if (!volume.ok()) return volume.status();
    context.source = o.volume;
    context.volume_shape = ShapeToString(*volume);
    context.volume_samples = volume->SampleCount();
    context.padding = o.padding;
    field = ToVertexGrid(*volume, *ParsePadding(o.padding));
  }
  context.read_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return field;
}

int RunTable1Command(const Table1Flags& o) {
  if (absl::Status st = CheckFlags(o); !st.ok()) return ReportError(st);
  Table1Context context;
  absl::StatusOr<ScalarField> field = ReadField(o, context);
  if (!field.ok()) return ReportError(field.status());
  const int d = field->dim;
  Table1Options options;
  if (o.target_cubes > 0) {
    options.target_cubes = o.target_cubes;
  } else {
    (o.relative ? options.relative_epsilon : options.epsilon) = o.error;
  }
  options.search_iterations = o.search_iterations;
  options.iso = o.iso;
  options.keep_meshes = !o.vtu_prefix.empty() || o.iso.has_value();
  // Bad input fails first, then a bad output path, both before the work.
  absl::StatusOr<int> N = Table1GridLevel(*field);
  if (!N.ok()) return ReportError(N.status());
  if (options.keep_meshes && d != 2 && d != 3) {
    return ReportError(absl::InvalidArgumentError(absl::StrCat(
        "--vtu-prefix and --iso need dim 2 or 3; the field has dim ", d)));
  }
  if (absl::Status st = ValidateTable1Options(options, d); !st.ok()) return ReportError(st);
  struct Output {
    std::string key;  // "vtu:" or "ply:", then a row key
    std::unique_ptr<OutputFile> file;
  };
  std::vector<Output> outputs;
  std::vector<std::string> meshes = {"C", "sigma_h", "sigma_h_centres"};
  if (d == 3) meshes.push_back("sigma_p");
  meshes.push_back("sigma_d");
  for (const auto& [kind, prefix, suffix] :
       {std::tuple{"vtu:", o.vtu_prefix, ".vtu"}, {"ply:", o.surface_prefix, ".ply"}}) {
    if (prefix.empty()) continue;
    for (const std::string& m : meshes) {
      absl::StatusOr<std::unique_ptr<OutputFile>> f =
          OutputFile::Create(absl::StrCat(prefix, "_", m, suffix));
      if (!f.ok()) return ReportError(f.status());
      outputs.push_back({kind + m, std::move(*f)});
    }
  }
  auto stream = [&](const std::string& key) -> std::ostream& {
    for (Output& out : outputs) {
      if (out.key == key) return out.file->stream();
    }
    std::abort();  // every key written was created above
  };

  StageProgress progress("table1");
  progress.Stage("building C, Sigma_h, Sigma_p and Sigma_d");
  absl::StatusOr<Table1Report> report = RunTable1(*field, options);
  progress.Stage("writing");
  if (!report.ok()) return ReportError(report.status());
  if (report->meshes) {
    const Table1Meshes& kept = *report->meshes;
    absl::Status st;
    if (!o.vtu_prefix.empty()) {
      st.Update(WriteCubesVtu(kept.cubes, stream("vtu:C"), [&](const double* x) {
        return InterpolateField(*field, *N, x);
      }));
      for (const Table1Mesh& m : kept.simplicial) {
        st.Update(WriteVtu(m.mesh, stream("vtu:" + m.key), &m.values));
      }
    }
    if (o.iso) {
      st.Update(WritePly(kept.cubes_surface, stream("ply:C")));
      for (const Table1Mesh& m : kept.simplicial) {
        st.Update(WritePly(m.surface, stream("ply:" + m.key)));
      }
    }
    if (!st.ok()) return ReportError(st);
  }
  for (Output& out : outputs) {
    if (absl::Status st = out.file->Commit(); !st.ok()) return ReportError(st);
    context.outputs.push_back(out.file->path());
  }
  progress.Done();
  if (o.json) {
    PrintTable1Json(*report, context, std::cout);
  } else {
    PrintTable1Text(*report, context, std::cout);
  }
  return report->pass() ? kExitOk : kExitCheckFailed;
}

}  // namespace

Command AddTable1Command(CLI::App& app) {
  auto o = std::make_shared<Table1Flags>();
  CLI::App* sub = app.add_subcommand(
      "table1",
      "Reproduce Table 1 of the paper on a volume: C, Sigma_h (and the every-centre "
      "variant), Sigma_p, Sigma_d from one error threshold");
  sub->add_option("--volume", o->volume,
                  "raw volume (.raw, .raw.gz) or NRRD (.nrrd, .nhdr)");
  sub->add_option("--dims", o->dims, "raw volume dimensions X,Y,Z (default: from the name)");
  sub->add_option("--type", o->type, "raw sample type: uint8, uint16, float32");
  sub->add_option("--endian", o->endian, "raw byte order: little (default), big");
  sub->add_option("--padding", o->padding,
                  "fill of the (2^N+1)^d grid beyond the volume: clamp (default), zero, min");
  sub->add_option("--synthetic", o->synthetic,
                  "a synthetic field instead of --volume: sphere, torus, marschner-lobb, "
                  "hydrogen (sphere in 4D: moving over time)");
  sub->add_option("--dim", o->dim, "dimension of the synthetic field (default 3)");
  sub->add_option("--level", o->level, "grid level N of the synthetic field ((2^N+1)^d)");
  sub->add_option("--error", o->error, "error threshold epsilon (absolute units)");
  sub->add_flag("--relative", o->relative, "--error is a fraction of the value range");
  sub->add_option("--target-cubes", o->target_cubes,
                  "search epsilon so that |C| after balancing is within 1% of this");
  sub->add_option("--search-iterations", o->search_iterations,
                  "most |C| evaluations in the search (default 40)");
  sub->add_flag("--json", o->json, "print everything as one JSON object");
  sub->add_option("--vtu-prefix", o->vtu_prefix,
                  "write P_C.vtu, P_sigma_h.vtu, P_sigma_h_centres.vtu, P_sigma_p.vtu, "
                  "P_sigma_d.vtu (point data value, cell data level)");
  sub->add_option("--iso", o->iso, "isovalue for the isosurfaces");
  sub->add_option("--surface-prefix", o->surface_prefix,
                  "write the isosurfaces as P_<mesh>.ply (with --iso)");
  return {sub, [o] { return RunTable1Command(*o); }};
}

}  // namespace diamesh::cli
