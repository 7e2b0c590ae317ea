#include "experiment/table1.h"

#include <chrono>
#include <cmath>
#include <sstream>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/adapt/interpolation_error.h"
#include "core/bisection/refined_diamonds.h"
#include "core/cubes/balance.h"
#include "core/encoding/diamond_file.h"
#include "core/field/field_interpolation.h"
#include "core/field/grid_sampling.h"
#include "core/io/cubes_format.h"
#include "core/validate/validate.h"
#include "experiment/table1_pipeline.h"

namespace diamesh {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

int64_t ExplicitBytes(const SimplexMesh& m) {
  return 4 * static_cast<int64_t>(m.simplices.size()) + 4 * static_cast<int64_t>(m.coords.size());
}

absl::Status CheckEqual(int64_t got, int64_t want) {
  return got == want ? absl::OkStatus()
                     : absl::FailedPreconditionError(
                           absl::StrCat("got ", got, ", expected ", want));
}

Table1Row SimplicialRow(std::string key, std::string label, const SimplexMesh& m,
                        double seconds) {
  Table1Row r;
  r.key = std::move(key);
  r.label = std::move(label);
  r.vertices = static_cast<int64_t>(m.num_vertices());
  r.simplices = static_cast<int64_t>(m.num_simplices());
  r.build_seconds = seconds;
  r.explicit_bytes = ExplicitBytes(m);
  return r;
}

}  // namespace

bool Table1Report::pass() const {
  for (const Table1Check& c : checks) {
    if (!c.status.ok()) return false;
  }
  return true;
}

const Table1Row* Table1Report::FindRow(std::string_view key) const {
  for (const Table1Row& r : rows) {
    if (r.key == key) return &r;
  }
  return nullptr;
}

absl::StatusOr<int> Table1GridLevel(const ScalarField& field) {
  if (absl::Status st = ValidateScalarField(field); !st.ok()) return st;
  const int N = VertexGridLevelFor(field.size[0]);
  if (!CheckVertexGrid(field, N).ok()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the field has ", ShapeToString(field),
        " samples; Table 1 needs the (2^N + 1)^d vertex grid (e.g. 17 or 33 per axis)"));
  }
  if (N < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the vertex grid has level ", N, " (", ShapeToString(field),
        " samples); Table 1 needs N >= 1"));
  }
  return N;
}

absl::Status ValidateTable1Options(const Table1Options& options, int dim) {
  std::vector<std::string> given;
  if (options.epsilon) given.push_back("epsilon");
  if (options.relative_epsilon) given.push_back("relative_epsilon");
  if (options.target_cubes) given.push_back("target_cubes");
  if (given.size() != 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "Table1Options: give exactly one of epsilon, relative_epsilon and target_cubes; got ",
        given.empty() ? "none" : absl::StrJoin(given, " and ")));
  }
  for (const auto& [name, value] : {std::pair{"epsilon", options.epsilon},
                                    std::pair{"relative_epsilon", options.relative_epsilon}}) {
    if (value && !(std::isfinite(*value) && *value >= 0)) {
      return absl::InvalidArgumentError(
          absl::StrCat("Table1Options.", name, " must be a finite number >= 0; got ", *value));
    }
  }
  if (options.target_cubes && *options.target_cubes < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "Table1Options.target_cubes must be at least 1; got ", *options.target_cubes));
  }
  if (options.search_iterations < 3) {
    return absl::InvalidArgumentError(absl::StrCat(
        "Table1Options.search_iterations must be at least 3; got ", options.search_iterations));
  }
  if (options.iso && !std::isfinite(*options.iso)) {
    return absl::InvalidArgumentError("Table1Options.iso must be a finite number");
  }
  if (options.iso && dim != 2 && dim != 3) {
    return absl::InvalidArgumentError(absl::StrCat(
        "Table1Options.iso needs a field of dim 2 or 3 (isosurfaces); the field has dim ", dim));
  }
  return absl::OkStatus();
}

absl::StatusOr<Table1Report> RunTable1(const ScalarField& field, const Table1Options& options) {
  absl::StatusOr<int> level = Table1GridLevel(field);
  if (!level.ok()) return level.status();
  const int N = *level;
  const int d = field.dim;
  if (absl::Status st = ValidateTable1Options(options, d); !st.ok()) return st;

  Table1Report report;
  report.dim = d;
  report.N = N;
  report.grid_shape = ShapeToString(field);
  report.samples = field.SampleCount();
  report.range = field.range();
  report.iso = options.iso;

  // The threshold.
  if (options.target_cubes) {
    const Clock::time_point t0 = Clock::now();
    report.target_cubes = *options.target_cubes;
    report.search =
        SearchEpsilonForCubes(field, N, *options.target_cubes, options.search_iterations);
    report.stages.push_back({"epsilon search", SecondsSince(t0)});
    report.epsilon = report.search->epsilon;
  } else if (options.relative_epsilon) {
    report.epsilon = *options.relative_epsilon * report.range.span();
  } else {
    report.epsilon = *options.epsilon;
  }
  report.epsilon_fraction = ErrorFraction(report.epsilon, report.range);

  // The meshes, one stage at a time.
  Table1Pipeline pipeline(field, N, report.epsilon);
  double seconds[kNumTable1Stages] = {};
  for (int k = 0; k < kNumTable1Stages; ++k) {
    const auto stage = static_cast<Table1Stage>(k);
    if (stage == Table1Stage::kSigmaP && d != 3) continue;
    const Clock::time_point t0 = Clock::now();
    if (absl::Status st = pipeline.Run(stage); !st.ok()) return st;
    seconds[k] = SecondsSince(t0);
    report.stages.push_back({std::string(Table1StageName(stage)), seconds[k]});
  }
  auto seconds_of = [&](Table1Stage stage) { return seconds[static_cast<int>(stage)]; };
  const Table1Outputs& out = pipeline.outputs();
  const CubeMesh& cubes = out.cubes;
  report.cubes_before_balance = static_cast<int64_t>(out.refined_cubes.cubes.size());

  // Encodings: a failed one is a failed check.
  auto diamonds_bytes = [&](const SimplexMesh& m, const std::string& label) -> int64_t {
    absl::StatusOr<DiamondRecords> r = EncodeSimplices(m);
    report.checks.push_back({label, "diamond encoding", r.status()});
    if (!r.ok()) return -1;
    return static_cast<int64_t>(
        SerializeDiamonds({MeshFamily::kCubeTriangulation, std::move(*r)}).size());
  };
  const int64_t h_bytes = diamonds_bytes(out.sigma_h, "Sigma_h");
  const int64_t hv_bytes = diamonds_bytes(out.sigma_h_centres, "Sigma_h'");
  const int64_t d_bytes = static_cast<int64_t>(
      SerializeDiamonds({MeshFamily::kDiamondMesh, out.sigma_d_records}).size());
  std::ostringstream cubes_text;
  WriteCubes(cubes, cubes_text);

  // Rows.
  const RefinedDiamonds in_cubes = CountRefinedInCubes(cubes, false);
  const RefinedDiamonds in_cubes_v = CountRefinedInCubes(cubes, true);
  {
    Table1Row r;
    r.key = "C";
    r.label = "C";
    r.vertices = in_cubes.corners;
    r.primitives = static_cast<int64_t>(cubes.cubes.size());
    r.build_seconds = seconds_of(Table1Stage::kRefineCubes) + seconds_of(Table1Stage::kBalance);
    r.bytes = 9 * r.primitives;
    r.bytes_kind = "9 B/cube (Morton code + level)";
    r.text_bytes = static_cast<int64_t>(cubes_text.str().size());
    report.rows.push_back(r);
  }
  {
    Table1Row r =
        SimplicialRow("sigma_h", "Sigma_h", out.sigma_h, seconds_of(Table1Stage::kSigmaH));
    r.primitives = CountDiamonds(out.sigma_h);
    r.refined = in_cubes.refined;
    r.new_vertices = in_cubes.new_vertices;
    r.bytes = h_bytes;
    r.bytes_kind = ".diamonds";
    report.rows.push_back(r);
    Table1Row v = SimplicialRow("sigma_h_centres", "Sigma_h'", out.sigma_h_centres,
                                seconds_of(Table1Stage::kSigmaHCentres));
    v.primitives = CountDiamonds(out.sigma_h_centres);
    v.refined = in_cubes_v.refined;
    v.new_vertices = in_cubes_v.new_vertices;
    v.bytes = hv_bytes;
    v.bytes_kind = ".diamonds";
    report.rows.push_back(v);
  }
  if (d == 3) {
    Table1Row r =
        SimplicialRow("sigma_p", "Sigma_p", out.sigma_p, seconds_of(Table1Stage::kSigmaP));
    r.bytes = r.explicit_bytes;
    r.bytes_kind = "explicit";
    report.rows.push_back(r);
  }
  {
    Table1Row r = SimplicialRow(
        "sigma_d", "Sigma_d", out.sigma_d,
        seconds_of(Table1Stage::kSigmaDRefine) + seconds_of(Table1Stage::kSigmaDExtract));
    r.primitives = CountDiamonds(out.sigma_d);
    r.refined = static_cast<int64_t>(out.hierarchy->num_refined());
    r.bytes = d_bytes;
    r.bytes_kind = ".diamonds";
    report.rows.push_back(r);
  }

  // Checks.
  std::vector<Table1Check>& checks = report.checks;
  checks.push_back({"C", "valid tiling", ValidateCubeMesh(cubes)});
  {
    std::optional<std::string> bad = FindUnbalancedPair(cubes, Connectivity::kEdge);
    checks.push_back({"C", "edge-balanced",
                      bad ? absl::FailedPreconditionError(*bad) : absl::OkStatus()});
  }
  auto check_mesh = [&](const std::string& label, const SimplexMesh& m) {
    checks.push_back({label, "conforming", CheckConforming(m)});
    checks.push_back({label, "orientation", CheckOrientation(m)});
    checks.push_back({label, "volume", CheckVolume(m)});
  };
  check_mesh("Sigma_h", out.sigma_h);
  checks.push_back({"Sigma_h", "closed-form simplex count",
                    CheckEqual(static_cast<int64_t>(out.sigma_h.num_simplices()),
                               ClosedFormSimplexCount(cubes, false))});
  checks.push_back({"Sigma_h", "V = V(C) + new refined-diamond centres",
                    CheckEqual(static_cast<int64_t>(out.sigma_h.num_vertices()),
                               in_cubes.corners + in_cubes.new_vertices)});
  check_mesh("Sigma_h'", out.sigma_h_centres);
  checks.push_back({"Sigma_h'", "closed-form simplex count",
                    CheckEqual(static_cast<int64_t>(out.sigma_h_centres.num_simplices()),
                               ClosedFormSimplexCount(cubes, true))});
  checks.push_back({"Sigma_h'", "V = V(C) + new refined-diamond centres",
                    CheckEqual(static_cast<int64_t>(out.sigma_h_centres.num_vertices()),
                               in_cubes_v.corners + in_cubes_v.new_vertices)});
  if (d == 3) check_mesh("Sigma_p", out.sigma_p);
  check_mesh("Sigma_d", out.sigma_d);
  checks.push_back({"Sigma_d", "diamonds = records",
                    CheckEqual(CountDiamonds(out.sigma_d),
                               static_cast<int64_t>(out.sigma_d_records.size()))});
  checks.push_back({"Sigma_d", "V = refined + 2^d",
                    CheckEqual(static_cast<int64_t>(out.sigma_d.num_vertices()),
                               static_cast<int64_t>(out.hierarchy->num_refined()) +
                                   (int64_t{1} << d))});

  // Vertex values and isosurfaces.
  if (!options.iso && !options.keep_meshes) return report;
  Table1Outputs taken = pipeline.TakeOutputs();
  Table1Meshes meshes;
  meshes.simplicial.push_back({"sigma_h", "Sigma_h", std::move(taken.sigma_h), {}, {}});
  meshes.simplicial.push_back(
      {"sigma_h_centres", "Sigma_h'", std::move(taken.sigma_h_centres), {}, {}});
  if (d == 3) meshes.simplicial.push_back({"sigma_p", "Sigma_p", std::move(taken.sigma_p), {}, {}});
  meshes.simplicial.push_back({"sigma_d", "Sigma_d", std::move(taken.sigma_d), {}, {}});
  meshes.cubes = std::move(taken.cubes);
  for (Table1Mesh& m : meshes.simplicial) m.values = FieldAtVertices(field, N, m.mesh);
  if (options.iso) {
    double iso_seconds = 0;
    for (Table1Mesh& m : meshes.simplicial) {
      const Clock::time_point t0 = Clock::now();
      absl::StatusOr<TriangleMesh> s = ExtractIsosurface(m.mesh, m.values, *options.iso);
      iso_seconds += SecondsSince(t0);
      if (!s.ok()) return s.status();
      Table1Surface sf;
      sf.mesh = m.label;
      sf.triangles = static_cast<int64_t>(s->num_cells());
      sf.vertices = static_cast<int64_t>(s->num_points());
      const absl::Status w = CheckWatertight(*s);
      sf.watertight = w.ok();
      sf.message = std::string(w.message());
      sf.open_interior = CountWatertight(*s, 0.0, 1.0).open_interior;
      checks.push_back({m.label, "isosurface watertight", w});
      report.surfaces.push_back(sf);
      m.surface = std::move(*s);
    }
    const auto f_unit = [&](const double* x) { return InterpolateField(field, N, x); };
    const Clock::time_point t0 = Clock::now();
    absl::StatusOr<TriangleMesh> s = ExtractIsosurfaceFromCubes(meshes.cubes, f_unit, *options.iso);
    iso_seconds += SecondsSince(t0);
    if (!s.ok()) return s.status();
    Table1Surface sf;
    sf.mesh = "C";
    sf.triangles = static_cast<int64_t>(s->num_cells());
    sf.vertices = static_cast<int64_t>(s->num_points());
    sf.open_interior = CountWatertight(*s, 0.0, 1.0).open_interior;
    sf.watertight = sf.open_interior == 0;
    report.surfaces.push_back(sf);
    meshes.cubes_surface = std::move(*s);
    report.stages.push_back({"isosurface", iso_seconds});
  }
  if (options.keep_meshes) report.meshes = std::move(meshes);
  return report;
}

}  // namespace diamesh
