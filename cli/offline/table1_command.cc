// diamesh table1 --volume F [--dims X,Y,Z --type uint8|uint16|float32]
//                [--endian little|big] [--padding clamp|zero|min]
//                (--error E [--relative] | --target-cubes N)
//                [--json] [--vtu-prefix P] [--iso V --surface-prefix P]
// diamesh table1 --synthetic sphere|torus|marschner-lobb|hydrogen
//                [--dim D] --level N (--error E [--relative] | --target-cubes N) ...
//
// The experiment of Section 6 and Table 1 of Weiss & De Floriani (IMR 2010)
// on one scalar field and one threshold epsilon:
//   C        = Balance(RefineCubesByError(field, N, eps), edge)
//   Sigma_h  = Triangulate(C): Algorithm 2 as written (the default)
//   Sigma_h' = Triangulate(C) with refine_every_cube_centre: every cube's own
//              0-diamond refined too (the variant whose counts match Table 1;
//              it contradicts the paper's Figure 7a)
//   Sigma_p  = TriangulatePlantingaVegter(C) (3D only)
//   Sigma_d  = DecodeToMesh(RefineDiamondsByError(field, N, eps).Encode())
// and one row per mesh with Table 1's columns plus refined diamonds, build
// time and the bytes of each mesh's encoding.
//
// Columns.
//   vertices:   distinct vertices (C: distinct cube corners).
//   primitives: C: cubes; Sigma_h, Sigma_d: diamonds owning at least one
//               simplex (CountDiamonds; equal to the encoding's records).
//   simplices:  tetrahedra in 3D.
//   refined:    Sigma_d: the hierarchy's refined diamonds (num_refined()).
//               Sigma_h: the diamonds that Algorithm 2 refines inside some
//               cube, counted once: the distinct centres of the refined faces
//               (edges, squares, ..., the cube itself) over all cubes. This is
//               NOT the number of vertices of Sigma_h that are not corners of
//               C: a refined edge's (d-1)-diamond is centred at the edge's
//               midpoint, which is a corner of C by definition (that is the
//               refinement test), and a refined face whose neighbour across it
//               is finer is centred at a corner of C too. Both are printed;
//               the second ("new vertices") equals V(Sigma_h) - V(C).
//   bytes:      C: 9 per cube in memory (8-byte Morton code + level byte), and
//               the .cubes text; Sigma_h, Sigma_d: the serialized .diamonds
//               file (SerializeDiamonds); Sigma_p, and all simplicial meshes for
//               comparison: an explicit indexed mesh, 4 bytes per index and
//               4 per coordinate.
// Values at mesh vertices (VTU point data, isosurfaces): the field's sample at
// a grid point; at the half-way points of the finer grid (centres of level-N
// cubes in Sigma_h' and Sigma_p) the multilinear interpolation of the field,
// i.e. the average of the 2^k samples around it.
//
// Cell data "level" (VTU): the level of the cube of side 2^(scale+1) that
// holds the simplex (Triangulate's convention; for Sigma_d from the diamond,
// Diamond::cube_level). Sigma_d's hierarchy is over grid N+1 with the
// samples on its even points (error_refinement.h), like Sigma_h's vertex
// grid: its finest simplices are the Kuhn simplices of level-N cells, and
// every vertex is a sample.
//
// Exit status: 0, 1 when a check fails (conformity, volume, watertightness),
// 2 for bad input or flags.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "cli/commands.h"
#include "cli/file_io.h"
#include "core/adapt/epsilon_search.h"
#include "core/adapt/error_refinement.h"
#include "core/adapt/interpolation_error.h"
#include "core/baseline/plantinga_vegter.h"
#include "core/bisection/diamond_levels.h"
#include "core/bisection/refined_diamonds.h"
#include "core/bisection/triangulate.h"
#include "core/cubes/balance.h"
#include "core/encoding/diamond_encoding.h"
#include "core/encoding/diamond_file.h"
#include "core/field/field_interpolation.h"
#include "core/field/grid_sampling.h"
#include "core/field/scalar_field.h"
#include "core/field/synthetic_fields.h"
#include "core/field/volume_reader.h"
#include "core/grid/cube_mesh.h"
#include "core/hierarchy/diamond_hierarchy.h"
#include "core/io/cubes_format.h"
#include "core/io/vtu_writer.h"
#include "core/surface/isosurface.h"
#include "core/validate/validate.h"
#include "fmt/core.h"

namespace diamesh::cli {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

struct Table1Flags {
  std::string volume;
  std::string dims;
  std::string type;
  std::string endian;
  std::string padding = "clamp";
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


// ------------------------------------------------------------ reporting

std::string JsonString(std::string_view s) {
  std::string out = "\"";
  for (char ch : s) {
    switch (ch) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(ch) < 0x20) {
          out += fmt::format("\\u{:04x}", static_cast<unsigned char>(ch));
        } else {
          out += ch;
        }
    }
  }
  return out + "\"";
}

struct Row {
  std::string key;    // C, sigma_h, sigma_h_centres, sigma_p, sigma_d
  std::string label;  // as printed
  int64_t vertices = 0;
  int64_t primitives = -1;
  int64_t simplices = -1;
  int64_t refined = -1;
  int64_t new_vertices = -1;  // Sigma_h: refined-diamond centres not corners of C
  double build_seconds = 0;
  int64_t bytes = 0;
  std::string bytes_kind;
  int64_t explicit_bytes = -1;  // simplicial meshes: explicit indexed mesh
  int64_t text_bytes = -1;      // C: .cubes text
};

struct CheckLine {
  std::string mesh;
  std::string what;
  absl::Status status;
};

struct Surface {
  std::string mesh;
  int64_t triangles = 0;
  int64_t vertices = 0;
  bool watertight = true;  // simplicial meshes; C: cracks expected
  std::string message;
  int64_t open_interior = 0;
};

std::string Cell(int64_t v) { return v < 0 ? "-" : absl::StrCat(v); }

int64_t ExplicitBytes(const SimplexMesh& m) {
  return 4 * static_cast<int64_t>(m.simplices.size()) + 4 * static_cast<int64_t>(m.coords.size());
}

// ------------------------------------------------------------------ run

int RunTable1(const Table1Flags& o) {
  // Flags.
  if (o.volume.empty() == o.synthetic.empty()) {
    return ReportError(absl::InvalidArgumentError(
        "give exactly one of --volume FILE and --synthetic KIND"));
  }
  if ((o.error >= 0) == (o.target_cubes > 0)) {
    return ReportError(absl::InvalidArgumentError(
        "give exactly one of --error E (>= 0) and --target-cubes N (>= 1)"));
  }
  if (o.relative && o.error < 0) {
    return ReportError(absl::InvalidArgumentError("--relative needs --error"));
  }
  if (o.iso.has_value() != !o.surface_prefix.empty()) {
    return ReportError(absl::InvalidArgumentError("--iso and --surface-prefix go together"));
  }
  if (o.iso && !std::isfinite(*o.iso)) {
    return ReportError(absl::InvalidArgumentError("--iso must be a finite number"));
  }
  if (o.search_iterations < 3) {
    return ReportError(absl::InvalidArgumentError("--search-iterations must be at least 3"));
  }
  std::optional<Padding> padding = ParsePadding(o.padding);
  if (!padding) {
    return ReportError(absl::InvalidArgumentError(
        absl::StrCat("--padding '", o.padding, "': expected clamp, zero or min")));
  }
  if (!o.type.empty() && !ParseSampleType(o.type)) {
    return ReportError(absl::InvalidArgumentError(
        absl::StrCat("--type '", o.type, "': expected uint8, uint16 or float32")));
  }
  if (!o.endian.empty() && !ParseEndian(o.endian)) {
    return ReportError(absl::InvalidArgumentError(
        absl::StrCat("--endian '", o.endian, "': expected little or big")));
  }
  std::optional<SyntheticKind> kind;
  if (!o.synthetic.empty()) {
    kind = ParseSyntheticKind(o.synthetic);
    if (!kind) {
      return ReportError(absl::InvalidArgumentError(absl::StrCat(
          "--synthetic '", o.synthetic, "': expected one of ", std::string(kSyntheticKindNames))));
    }
    if (o.level < 0) {
      return ReportError(absl::InvalidArgumentError("--synthetic needs --level N"));
    }
    if (!IsSupportedDim(o.dim)) {
      return ReportError(absl::InvalidArgumentError(absl::StrCat(
          "--dim ", o.dim, " is outside [", kMinDim, ", ", kMaxDim, "]")));
    }
  }
  // A dimension known before reading: reject VTU/iso output for 4D early.
  const bool wants_3d_output = !o.vtu_prefix.empty() || o.iso.has_value();

  // Read.
  const Clock::time_point t_read0 = Clock::now();
  std::string source, type_desc;
  ScalarField field;
  int N = 0;
  int64_t volume_samples = 0;
  std::string volume_shape;
  if (kind) {
    absl::StatusOr<ScalarField> f = SampleSynthetic(*kind, o.dim, o.level);
    if (!f.ok()) return ReportError(f.status());
    field = std::move(*f);
    N = o.level;
    source = absl::StrCat("synthetic ", std::string(SyntheticKindName(*kind)), " (dim ", o.dim, ")");
    type_desc = "float32";
    volume_shape = ShapeToString(field);
    volume_samples = field.SampleCount();
  } else {
    absl::StatusOr<ScalarField> volume = ReadVolumeFile({o.volume, o.dims, o.type, o.endian}, &type_desc);
    if (!volume.ok()) return ReportError(volume.status());
    volume_shape = ShapeToString(*volume);
    volume_samples = volume->SampleCount();
    absl::StatusOr<ScalarField> g = ToVertexGrid(*volume, *padding, &N);
    if (!g.ok()) return ReportError(g.status());
    field = std::move(*g);
    source = o.volume;
  }
  const Clock::time_point t_read1 = Clock::now();
  const int d = field.dim;
  if (N < 1) {
    return ReportError(absl::InvalidArgumentError(
        absl::StrCat("the vertex grid has level ", N, "; table1 needs N >= 1")));
  }
  if (wants_3d_output && d != 2 && d != 3) {
    return ReportError(absl::InvalidArgumentError(absl::StrCat(
        "--vtu-prefix and --iso need dim 2 or 3; the field has dim ", d)));
  }
  const ValueRange range = field.range();
  const int64_t samples = field.SampleCount();

  // The outputs, created first so that a bad path fails before the work.
  struct Output {
    std::string key;
    std::unique_ptr<OutputFile> file;
  };
  std::vector<Output> outputs;
  auto add_output = [&](const std::string& key, const std::string& path) -> absl::Status {
    absl::StatusOr<std::unique_ptr<OutputFile>> f = OutputFile::Create(path);
    if (!f.ok()) return f.status();
    outputs.push_back({key, std::move(*f)});
    return absl::OkStatus();
  };
  std::vector<std::string> simplicial = {"sigma_h", "sigma_h_centres"};
  if (d == 3) simplicial.push_back("sigma_p");
  simplicial.push_back("sigma_d");
  if (!o.vtu_prefix.empty()) {
    if (absl::Status st = add_output("vtu:C", o.vtu_prefix + "_C.vtu"); !st.ok()) {
      return ReportError(st);
    }
    for (const std::string& m : simplicial) {
      if (absl::Status st = add_output("vtu:" + m, o.vtu_prefix + "_" + m + ".vtu"); !st.ok()) {
        return ReportError(st);
      }
    }
  }
  if (o.iso) {
    if (absl::Status st = add_output("ply:C", o.surface_prefix + "_C.ply"); !st.ok()) {
      return ReportError(st);
    }
    for (const std::string& m : simplicial) {
      if (absl::Status st = add_output("ply:" + m, o.surface_prefix + "_" + m + ".ply");
          !st.ok()) {
        return ReportError(st);
      }
    }
  }
  auto output = [&](const std::string& key) -> OutputFile* {
    for (Output& out : outputs) {
      if (out.key == key) return out.file.get();
    }
    return nullptr;
  };

  // The threshold.
  std::optional<EpsilonSearch> search;
  double eps = 0;
  const Clock::time_point t_search0 = Clock::now();
  if (o.target_cubes > 0) {
    search = SearchEpsilonForCubes(field, N, o.target_cubes, o.search_iterations);
    eps = search->epsilon;
  } else {
    eps = o.relative ? o.error * range.span() : o.error;
  }
  const Clock::time_point t_search1 = Clock::now();

  // C.
  const Clock::time_point t_c0 = Clock::now();
  absl::StatusOr<CubeMesh> refined = RefineCubesByError(field, N, eps);
  if (!refined.ok()) return ReportError(refined.status());
  const Clock::time_point t_c1 = Clock::now();
  const CubeMesh cubes = Balance(*refined, Connectivity::kEdge);
  const Clock::time_point t_c2 = Clock::now();
  const size_t cubes_before = refined->cubes.size();

  // Sigma_h and the variant.
  TriangulateOptions topt;
  topt.validate = false;  // C is edge-balanced by construction (checked below)
  absl::StatusOr<SimplexMesh> sigma_h = Triangulate(cubes, topt);
  if (!sigma_h.ok()) return ReportError(sigma_h.status());
  const Clock::time_point t_h1 = Clock::now();
  TriangulateOptions vopt = topt;
  vopt.refine_every_cube_centre = true;
  absl::StatusOr<SimplexMesh> sigma_hv = Triangulate(cubes, vopt);
  if (!sigma_hv.ok()) return ReportError(sigma_hv.status());
  const Clock::time_point t_hv1 = Clock::now();

  // Sigma_p.
  std::optional<SimplexMesh> sigma_p;
  Clock::time_point t_p0 = Clock::now(), t_p1 = t_p0;
  if (d == 3) {
    absl::StatusOr<SimplexMesh> p = TriangulatePlantingaVegter(cubes);
    if (!p.ok()) return ReportError(p.status());
    sigma_p = std::move(*p);
    t_p1 = Clock::now();
  }

  // Sigma_d.
  const Clock::time_point t_d0 = Clock::now();
  absl::StatusOr<DiamondHierarchy> hierarchy = RefineDiamondsByError(field, N, eps);
  if (!hierarchy.ok()) return ReportError(hierarchy.status());
  const Clock::time_point t_d1 = Clock::now();
  const DiamondRecords d_records = hierarchy->Encode();
  SimplexMesh sigma_d = DecodeToMesh(d_records);
  const Clock::time_point t_d2 = Clock::now();
  if (sigma_d.level.empty()) FillDiamondLevels(sigma_d);

  // Encodings.
  std::vector<CheckLine> checks;
  auto encode = [&](const SimplexMesh& m, const std::string& name,
                    DiamondRecords* records) -> int64_t {
    absl::StatusOr<DiamondRecords> r = EncodeSimplices(m);
    checks.push_back({name, "diamond encoding", r.status()});
    if (!r.ok()) return -1;
    *records = std::move(*r);
    return static_cast<int64_t>(
        SerializeDiamonds({MeshFamily::kCubeTriangulation, *records}).size());
  };
  DiamondRecords h_records, hv_records;
  const int64_t h_bytes = encode(*sigma_h, "Sigma_h", &h_records);
  const int64_t hv_bytes = encode(*sigma_hv, "Sigma_h'", &hv_records);
  const int64_t d_bytes =
      static_cast<int64_t>(SerializeDiamonds({MeshFamily::kDiamondMesh, d_records}).size());
  std::ostringstream cubes_text;
  WriteCubes(cubes, cubes_text);

  // Rows.
  const RefinedDiamonds in_cubes = CountRefinedInCubes(cubes, false);
  const RefinedDiamonds in_cubes_v = CountRefinedInCubes(cubes, true);
  std::vector<Row> rows;
  {
    Row r;
    r.key = "C";
    r.label = "C";
    r.vertices = in_cubes.corners;
    r.primitives = static_cast<int64_t>(cubes.cubes.size());
    r.build_seconds = Seconds(t_c0, t_c2);
    r.bytes = 9 * r.primitives;
    r.bytes_kind = "9 B/cube (Morton code + level)";
    r.text_bytes = static_cast<int64_t>(cubes_text.str().size());
    rows.push_back(r);
  }
  auto simplicial_row = [&](const std::string& key, const std::string& label,
                            const SimplexMesh& m, double seconds) {
    Row r;
    r.key = key;
    r.label = label;
    r.vertices = static_cast<int64_t>(m.num_vertices());
    r.simplices = static_cast<int64_t>(m.num_simplices());
    r.build_seconds = seconds;
    r.explicit_bytes = ExplicitBytes(m);
    return r;
  };
  {
    Row r = simplicial_row("sigma_h", "Sigma_h", *sigma_h, Seconds(t_c2, t_h1));
    r.primitives = CountDiamonds(*sigma_h);
    r.refined = in_cubes.refined;
    r.new_vertices = in_cubes.new_vertices;
    r.bytes = h_bytes;
    r.bytes_kind = ".diamonds";
    rows.push_back(r);
    Row v = simplicial_row("sigma_h_centres", "Sigma_h'", *sigma_hv, Seconds(t_h1, t_hv1));
    v.primitives = CountDiamonds(*sigma_hv);
    v.refined = in_cubes_v.refined;
    v.new_vertices = in_cubes_v.new_vertices;
    v.bytes = hv_bytes;
    v.bytes_kind = ".diamonds";
    rows.push_back(v);
  }
  if (sigma_p) {
    Row r = simplicial_row("sigma_p", "Sigma_p", *sigma_p, Seconds(t_p0, t_p1));
    r.bytes = r.explicit_bytes;
    r.bytes_kind = "explicit";
    rows.push_back(r);
  }
  {
    Row r = simplicial_row("sigma_d", "Sigma_d", sigma_d, Seconds(t_d0, t_d2));
    r.primitives = CountDiamonds(sigma_d);
    r.refined = static_cast<int64_t>(hierarchy->num_refined());
    r.bytes = d_bytes;
    r.bytes_kind = ".diamonds";
    rows.push_back(r);
  }

  // Checks.
  checks.push_back({"C", "valid tiling", ValidateCubeMesh(cubes)});
  {
    std::optional<std::string> bad = FindUnbalancedPair(cubes, Connectivity::kEdge);
    checks.push_back({"C", "edge-balanced",
                      bad ? absl::FailedPreconditionError(*bad) : absl::OkStatus()});
  }
  auto check_mesh = [&](const std::string& name, const SimplexMesh& m) {
    checks.push_back({name, "conforming", CheckConforming(m)});
    checks.push_back({name, "orientation", CheckOrientation(m)});
    checks.push_back({name, "volume", CheckVolume(m)});
  };
  auto expect_eq = [&](const std::string& name, const std::string& what, int64_t got,
                       int64_t want) {
    checks.push_back({name, what,
                      got == want ? absl::OkStatus()
                                  : absl::FailedPreconditionError(
                                        absl::StrCat("got ", got, ", expected ", want))});
  };
  check_mesh("Sigma_h", *sigma_h);
  expect_eq("Sigma_h", "closed-form simplex count",
            static_cast<int64_t>(sigma_h->num_simplices()), ClosedFormSimplexCount(cubes, false));
  expect_eq("Sigma_h", "V = V(C) + new refined-diamond centres",
            static_cast<int64_t>(sigma_h->num_vertices()),
            in_cubes.corners + in_cubes.new_vertices);
  check_mesh("Sigma_h'", *sigma_hv);
  expect_eq("Sigma_h'", "closed-form simplex count",
            static_cast<int64_t>(sigma_hv->num_simplices()), ClosedFormSimplexCount(cubes, true));
  expect_eq("Sigma_h'", "V = V(C) + new refined-diamond centres",
            static_cast<int64_t>(sigma_hv->num_vertices()),
            in_cubes_v.corners + in_cubes_v.new_vertices);
  if (sigma_p) check_mesh("Sigma_p", *sigma_p);
  check_mesh("Sigma_d", sigma_d);
  expect_eq("Sigma_d", "diamonds = records", CountDiamonds(sigma_d),
            static_cast<int64_t>(d_records.size()));
  expect_eq("Sigma_d", "V = refined + 2^d", static_cast<int64_t>(sigma_d.num_vertices()),
            static_cast<int64_t>(hierarchy->num_refined()) + (int64_t{1} << d));

  // Vertex values, VTU files and isosurfaces.
  const auto f_unit = [&](const double* x) { return InterpolateField(field, N, x); };
  struct Named {
    std::string key;
    std::string label;
    const SimplexMesh* mesh;
  };
  std::vector<Named> meshes = {{"sigma_h", "Sigma_h", &*sigma_h},
                               {"sigma_h_centres", "Sigma_h'", &*sigma_hv}};
  if (sigma_p) meshes.push_back({"sigma_p", "Sigma_p", &*sigma_p});
  meshes.push_back({"sigma_d", "Sigma_d", &sigma_d});
  std::vector<std::vector<float>> values;
  if (wants_3d_output) {
    for (const Named& m : meshes) values.push_back(FieldAtVertices(field, N, *m.mesh));
  }
  if (!o.vtu_prefix.empty()) {
    if (absl::Status st = WriteCubesVtu(cubes, output("vtu:C")->stream(), f_unit); !st.ok()) {
      return ReportError(st);
    }
    for (size_t i = 0; i < meshes.size(); ++i) {
      if (absl::Status st =
              WriteVtu(*meshes[i].mesh, output("vtu:" + meshes[i].key)->stream(), &values[i]);
          !st.ok()) {
        return ReportError(st);
      }
    }
  }
  std::vector<Surface> surfaces;
  double iso_seconds = 0;
  if (o.iso) {
    for (size_t i = 0; i < meshes.size(); ++i) {
      const Clock::time_point t0 = Clock::now();
      absl::StatusOr<TriangleMesh> s = ExtractIsosurface(*meshes[i].mesh, values[i], *o.iso);
      iso_seconds += Seconds(t0, Clock::now());
      if (!s.ok()) return ReportError(s.status());
      Surface sf;
      sf.mesh = meshes[i].label;
      sf.triangles = static_cast<int64_t>(s->num_cells());
      sf.vertices = static_cast<int64_t>(s->num_points());
      const absl::Status w = CheckWatertight(*s);
      sf.watertight = w.ok();
      sf.message = std::string(w.message());
      sf.open_interior = CountWatertight(*s, 0.0, 1.0).open_interior;
      checks.push_back({meshes[i].label, "isosurface watertight", w});
      if (absl::Status st = WritePly(*s, output("ply:" + meshes[i].key)->stream()); !st.ok()) {
        return ReportError(st);
      }
      surfaces.push_back(sf);
    }
    const Clock::time_point t0 = Clock::now();
    absl::StatusOr<TriangleMesh> s = ExtractIsosurfaceFromCubes(cubes, f_unit, *o.iso);
    iso_seconds += Seconds(t0, Clock::now());
    if (!s.ok()) return ReportError(s.status());
    Surface sf;
    sf.mesh = "C";
    sf.triangles = static_cast<int64_t>(s->num_cells());
    sf.vertices = static_cast<int64_t>(s->num_points());
    sf.open_interior = CountWatertight(*s, 0.0, 1.0).open_interior;
    sf.watertight = sf.open_interior == 0;
    if (absl::Status st = WritePly(*s, output("ply:C")->stream()); !st.ok()) {
      return ReportError(st);
    }
    surfaces.push_back(sf);
  }
  for (Output& out : outputs) {
    if (absl::Status st = out.file->Commit(); !st.ok()) return ReportError(st);
  }
  bool all_pass = true;
  for (const CheckLine& c : checks) all_pass = all_pass && c.status.ok();

  // Stages.
  struct Stage {
    const char* name;
    double seconds;
  };
  std::vector<Stage> stages = {{"read", Seconds(t_read0, t_read1)}};
  if (search) stages.push_back({"epsilon search", Seconds(t_search0, t_search1)});
  stages.push_back({"error+C", Seconds(t_c0, t_c1)});
  stages.push_back({"balance", Seconds(t_c1, t_c2)});
  stages.push_back({"Sigma_h", Seconds(t_c2, t_h1)});
  stages.push_back({"Sigma_h'", Seconds(t_h1, t_hv1)});
  if (sigma_p) stages.push_back({"Sigma_p", Seconds(t_p0, t_p1)});
  stages.push_back({"Sigma_d refine", Seconds(t_d0, t_d1)});
  stages.push_back({"Sigma_d extract", Seconds(t_d1, t_d2)});
  if (o.iso) stages.push_back({"isosurface", iso_seconds});
  double pipeline = 0;
  for (const Stage& s : stages) {
    if (std::string_view(s.name) != "epsilon search") pipeline += s.seconds;
  }
  const double error_rate = Seconds(t_c0, t_c1) > 0 ? samples / Seconds(t_c0, t_c1) : 0;
  const double pipeline_rate = pipeline > 0 ? samples / pipeline : 0;
  const double eps_fraction = ErrorFraction(eps, range);
  const std::string simplex_name = d == 3 ? "tetrahedra" : d == 2 ? "triangles" : "simplices";

  if (o.json) {
    std::string j = "{";
    absl::StrAppend(&j, "\"source\": ", JsonString(source), ", \"type\": ", JsonString(type_desc),
                    ", \"dim\": ", d, ", \"volume_shape\": ", JsonString(volume_shape),
                    ", \"volume_samples\": ", volume_samples, ", \"N\": ", N,
                    ", \"grid_shape\": ", JsonString(ShapeToString(field)),
                    ", \"samples\": ", samples,
                    ", \"padding\": ", JsonString(kind ? "none" : o.padding),
                    ", \"range\": {\"min\": ", fmt::format("{}", range.min),
                    ", \"max\": ", fmt::format("{}", range.max), "}",
                    ", \"epsilon\": ", fmt::format("{:.9g}", eps),
                    ", \"epsilon_fraction\": ", fmt::format("{:.9g}", eps_fraction));
    if (search) {
      absl::StrAppend(&j, ", \"search\": {\"target_cubes\": ", o.target_cubes,
                      ", \"cubes\": ", search->cubes, ", \"evaluations\": ",
                      search->evaluations, ", \"within_1_percent\": ",
                      search->within ? "true" : "false", ", \"note\": ",
                      JsonString(search->note), "}");
    }
    absl::StrAppend(&j, ", \"cubes_before_balance\": ", cubes_before, ", \"rows\": [");
    for (size_t i = 0; i < rows.size(); ++i) {
      const Row& r = rows[i];
      auto opt = [](int64_t v) { return v < 0 ? std::string("null") : absl::StrCat(v); };
      absl::StrAppend(&j, i ? ", " : "", "{\"mesh\": ", JsonString(r.key),
                      ", \"label\": ", JsonString(r.label), ", \"vertices\": ", r.vertices,
                      ", \"primitives\": ", opt(r.primitives), ", \"simplices\": ",
                      opt(r.simplices), ", \"refined\": ", opt(r.refined),
                      ", \"new_vertices\": ", opt(r.new_vertices),
                      ", \"build_seconds\": ", fmt::format("{:.6f}", r.build_seconds),
                      ", \"bytes\": ", r.bytes, ", \"bytes_kind\": ", JsonString(r.bytes_kind),
                      ", \"explicit_bytes\": ", opt(r.explicit_bytes),
                      ", \"text_bytes\": ", opt(r.text_bytes), "}");
    }
    absl::StrAppend(&j, "], \"stages\": {");
    for (size_t i = 0; i < stages.size(); ++i) {
      absl::StrAppend(&j, i ? ", " : "", JsonString(stages[i].name), ": ",
                      fmt::format("{:.6f}", stages[i].seconds));
    }
    absl::StrAppend(&j, "}, \"pipeline_seconds\": ", fmt::format("{:.6f}", pipeline),
                    ", \"error_samples_per_second\": ", fmt::format("{:.0f}", error_rate),
                    ", \"pipeline_samples_per_second\": ", fmt::format("{:.0f}", pipeline_rate),
                    ", \"checks\": [");
    for (size_t i = 0; i < checks.size(); ++i) {
      absl::StrAppend(&j, i ? ", " : "", "{\"mesh\": ", JsonString(checks[i].mesh),
                      ", \"check\": ", JsonString(checks[i].what), ", \"pass\": ",
                      checks[i].status.ok() ? "true" : "false", ", \"message\": ",
                      JsonString(std::string(checks[i].status.message())), "}");
    }
    absl::StrAppend(&j, "]");
    if (o.iso) {
      absl::StrAppend(&j, ", \"isosurface\": {\"iso\": ", fmt::format("{}", *o.iso),
                      ", \"surfaces\": [");
      for (size_t i = 0; i < surfaces.size(); ++i) {
        const Surface& s = surfaces[i];
        absl::StrAppend(&j, i ? ", " : "", "{\"mesh\": ", JsonString(s.mesh),
                        ", \"triangles\": ", s.triangles, ", \"vertices\": ", s.vertices,
                        ", \"watertight\": ", s.watertight ? "true" : "false",
                        ", \"open_interior_facets\": ", s.open_interior, "}");
      }
      absl::StrAppend(&j, "]}");
    }
    absl::StrAppend(&j, ", \"outputs\": [");
    for (size_t i = 0; i < outputs.size(); ++i) {
      absl::StrAppend(&j, i ? ", " : "", JsonString(outputs[i].file->path()));
    }
    absl::StrAppend(&j, "], \"pass\": ", all_pass ? "true" : "false", "}\n");
    fmt::print("{}", j);
    return all_pass ? kExitOk : kExitCheckFailed;
  }

  fmt::print("input:     {}, {} {} ({} samples)\n", source, volume_shape, type_desc,
             volume_samples);
  if (kind) {
    fmt::print("grid:      N = {}, {} samples ((2^N + 1)^{})\n", N, samples, d);
  } else {
    fmt::print("grid:      N = {}, padded to {} ({} samples), padding {}\n", N,
               ShapeToString(field), samples, o.padding);
  }
  fmt::print("range:     [{:.6g}, {:.6g}] (span {:.6g})\n", range.min, range.max, range.span());
  if (search) {
    fmt::print("search:    target |C| = {}: epsilon = {:.6g} gives |C| = {} ({:+.2f}%) after "
               "{} evaluations\n",
               o.target_cubes, eps, search->cubes,
               100.0 * (double(search->cubes) - double(o.target_cubes)) / double(o.target_cubes),
               search->evaluations);
    if (!search->within) fmt::print("           {}\n", search->note);
  }
  fmt::print("epsilon:   {:.6g} absolute = {:.6g} of the range\n", eps, eps_fraction);
  fmt::print("|C|:       {} cubes before edge balancing, {} after\n\n", cubes_before,
             cubes.cubes.size());
  fmt::print("{:<9} {:>10} {:>11} {:>11} {:>9} {:>10} {:>11} {:>11}\n", "mesh", "vertices",
             "primitives", simplex_name, "refined", "build ms", "bytes", "explicit");
  for (const Row& r : rows) {
    fmt::print("{:<9} {:>10} {:>11} {:>11} {:>9} {:>10.1f} {:>11} {:>11}\n", r.label,
               r.vertices, Cell(r.primitives), Cell(r.simplices), Cell(r.refined),
               1000 * r.build_seconds, r.bytes,
               r.key == "C" ? absl::StrCat(r.text_bytes, " txt") : Cell(r.explicit_bytes));
  }
  fmt::print(
      "\n  C: primitives = cubes; bytes = 9 per cube (Morton code + level), \"txt\" = the "
      ".cubes file.\n"
      "  Sigma_h:  Algorithm 2 as written (an unrefined cube keeps its {}! Kuhn simplices).\n"
      "  Sigma_h': VARIANT, every cube's own 0-diamond refined too (refine_every_cube_centre;\n"
      "            matches Table 1's counts, contradicts the paper's Figure 7a).\n",
      d);
  if (sigma_p) {
    fmt::print("  Sigma_p:  Plantinga-Vegter (a centre per cube, Delaunay faces); bytes = "
               "explicit.\n");
  } else {
    fmt::print("  Sigma_p:  absent (3D only).\n");
  }
  fmt::print(
      "  Sigma_d:  diamond mesh of the hierarchy refined with closure while error > "
      "epsilon.\n"
      "  primitives (Sigma_h, Sigma_d) = diamonds owning a simplex (= .diamonds records); "
      "bytes = .diamonds file;\n"
      "  explicit = indexed mesh, 4 B per index and per coordinate. refined: Sigma_d = "
      "hierarchy.num_refined();\n"
      "  Sigma_h = distinct diamonds refined inside some cube ({} of them new vertices, "
      "Sigma_h': {}).\n\n",
      in_cubes.new_vertices, in_cubes_v.new_vertices);
  fmt::print("times:    ");
  for (size_t i = 0; i < stages.size(); ++i) {
    fmt::print("{}", i == 0 ? " " : i % 5 == 0 ? ",\n           " : ", ");
    fmt::print("{} {:.1f} ms", stages[i].name, 1000 * stages[i].seconds);
  }
  fmt::print("\nrate:      {:.3g} samples/s in error+C, {:.3g} samples/s over the pipeline "
             "({:.1f} ms, search excluded)\n",
             error_rate, pipeline_rate, 1000 * pipeline);
  if (o.iso) {
    fmt::print("\nisosurface at {}:\n", *o.iso);
    const char* cell_name = d == 2 ? "segments " : "triangles";
    for (const Surface& s : surfaces) {
      if (s.mesh == "C") {
        fmt::print("  {:<9} {:>8} {}  cracks: {} open interior {} "
                   "(cell-by-cell on the octree)\n",
                   s.mesh, s.triangles, cell_name, s.open_interior,
                   d == 2 ? "endpoints" : "edges");
      } else {
        fmt::print("  {:<9} {:>8} {}  watertight {}{}\n", s.mesh, s.triangles, cell_name,
                   s.watertight ? "PASS" : "FAIL", s.watertight ? "" : ": " + s.message);
      }
    }
  }
  fmt::print("\nchecks:\n");
  for (const CheckLine& c : checks) {
    fmt::print("  {:<9} {:<40} {}{}\n", c.mesh, c.what, c.status.ok() ? "PASS" : "FAIL",
               c.status.ok() ? "" : absl::StrCat(": ", c.status.message()));
  }
  if (!outputs.empty()) {
    fmt::print("\nwrote:");
    for (const Output& out : outputs) fmt::print(" {}", out.file->path());
    fmt::print("\n");
  }
  fmt::print("{}\n", all_pass ? "PASS" : "FAIL");
  return all_pass ? kExitOk : kExitCheckFailed;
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
  return {sub, [o] { return RunTable1(*o); }};
}

}  // namespace diamesh::cli
