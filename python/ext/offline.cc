// The offline API's C++ half: cube meshes, triangulation, checks, files,
// the encoding, hierarchies, fields (Section 6) and Table 1. Each function
// takes arrays the Python layer has checked for dtype, shape and
// contiguity, and leaves the GIL while the library works.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <fstream>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "cli/resource_limits.h"
#include "core/cubes/size_estimate.h"
#include "core/adapt/error_refinement.h"
#include "core/bisection/diamond_levels.h"
#include "core/bisection/triangulate.h"
#include "core/cubes/balance.h"
#include "core/cubes/cube_mesh_generators.h"
#include "core/encoding/diamond_encoding.h"
#include "core/encoding/diamond_file.h"
#include "core/field/field_interpolation.h"
#include "core/field/grid_sampling.h"
#include "core/field/scalar_field.h"
#include "core/hierarchy/diamond_hierarchy.h"
#include "core/io/cubes_format.h"
#include "core/io/simplices_format.h"
#include "core/io/vtu_writer.h"
#include "core/surface/isosurface.h"
#include "core/validate/validate.h"
#include "experiment/table1.h"
#include "experiment/table1_pipeline.h"
#include "experiment/table1_report.h"
#include "python/ext/arrays.h"
#include "python/ext/status.h"

namespace diamesh::python {

namespace {

absl::Status Invalid(auto&&... parts) { return absl::InvalidArgumentError(absl::StrCat(parts...)); }

// The command line's limits (cli/resource_limits.h): max_cells 0 means
// what fits in half the machine's memory at the measured bytes per cell.
// The limit, its reason in the package's words (the argument max_cells).
cli::CellLimit CellLimitOf(uint64_t max_cells, uint64_t bytes_per_cell) {
  cli::CellLimit limit = cli::ResolveCellLimit(max_cells, bytes_per_cell);
  if (max_cells > 0) {
    limit.why = "max_cells";
  } else if (const size_t at = limit.why.find("set --max-cells"); at != std::string::npos) {
    limit.why = limit.why.substr(0, at) + "pass max_cells to change it";
  }
  return limit;
}

absl::Status CheckFits(std::string_view what, const CountEstimate& estimate,
                       std::string_view unit, uint64_t max_cells, uint64_t bytes_per_cell) {
  return cli::CheckCellLimit(what, estimate, unit, CellLimitOf(max_cells, bytes_per_cell));
}

// The balanced cubes, refused before they are built when over the limit.
absl::StatusOr<CubeMesh> BalancedWithin(const CubeMesh& mesh, Connectivity c, uint64_t max_cells) {
  const cli::CellLimit limit = CellLimitOf(max_cells, cli::kBalanceBytesPerCube);
  CubeMesh out;
  const CountEstimate made = Balancer().Run(mesh, c, out, limit.cells);
  if (absl::Status st = cli::CheckCellLimit(
          absl::StrCat("balancing ", mesh.cubes.size(), " cubes (dim ", mesh.dim, ")"), made,
          "cubes", limit);
      !st.ok()) {
    return st;
  }
  return out;
}

// cubes: (n, d+1) int64, rows (level, position...). Checked: the
// dimension, every level and position in range (FindRangeError).
CubeMesh CubesFromArray(const CArray<int64_t>& cubes) {
  if (cubes.ndim() != 2) OkOrRaise(Invalid("cubes: expected an (n, d+1) array"));
  const int d = static_cast<int>(cubes.shape(1)) - 1;
  if (!IsSupportedDim(d)) {
    OkOrRaise(Invalid("cubes: ", cubes.shape(1), " columns is dim ", d, "; dim must be in [",
                      kMinDim, ", ", kMaxDim, "] (columns: level, then d positions)"));
  }
  CubeMesh mesh;
  mesh.dim = d;
  const size_t n = cubes.shape(0);
  mesh.cubes.resize(n);
  const int64_t* row = cubes.data();
  for (size_t i = 0; i < n; ++i, row += d + 1) {
    if (row[0] < 0 || row[0] > MaxLevel(d)) {
      OkOrRaise(Invalid("cubes[", i, "]: level ", row[0], " is outside [0, ", MaxLevel(d),
                        "] for dim ", d));
    }
    Cube& c = mesh.cubes[i];
    c.level = static_cast<int>(row[0]);
    for (int k = 0; k < d; ++k) {
      if (row[k + 1] < 0 || row[k + 1] >= (int64_t{1} << c.level)) {
        OkOrRaise(Invalid("cubes[", i, "]: position ", row[k + 1], " on axis ", k + 1,
                          " is outside [0, 2^", c.level, ") for level ", c.level));
      }
      c.pos[k] = static_cast<uint32_t>(row[k + 1]);
    }
  }
  return mesh;
}

py::array_t<int64_t> CubesToArray(const CubeMesh& mesh) {
  const int d = mesh.dim;
  std::vector<int64_t> rows(mesh.cubes.size() * (d + 1));
  for (size_t i = 0; i < mesh.cubes.size(); ++i) {
    rows[i * (d + 1)] = mesh.cubes[i].level;
    for (int k = 0; k < d; ++k) rows[i * (d + 1) + 1 + k] = mesh.cubes[i].pos[k];
  }
  return TakeArray<int64_t>(std::move(rows), {static_cast<py::ssize_t>(mesh.cubes.size()), d + 1});
}

Connectivity ConnectivityOrRaise(const std::string& name) {
  const std::optional<Connectivity> c = ParseConnectivity(name);
  if (!c) OkOrRaise(Invalid("connect: '", name, "' is not one of face, edge, vertex"));
  return *c;
}

// A volume indexed volume[..., j, i] (axis 1, x, last, as a raw file read
// with numpy.fromfile(...).reshape(nz, ny, nx) is) as a ScalarField.
ScalarField FieldFromVolume(const CArray<float>& volume) {
  const int d = static_cast<int>(volume.ndim());
  if (!IsSupportedDim(d)) {
    OkOrRaise(Invalid("volume: ", d, " axes; a volume has ", kMinDim, " to ", kMaxDim));
  }
  std::array<int64_t, kMaxDim> size{1, 1, 1, 1, 1, 1};
  for (int k = 0; k < d; ++k) size[k] = volume.shape(d - 1 - k);
  ScalarField f = ValueOrRaise(MakeScalarField(d, size));
  std::copy(volume.data(), volume.data() + volume.size(), f.values.begin());
  return f;
}

Padding PaddingOrRaise(const std::string& name) {
  const std::optional<Padding> p = ParsePadding(name);
  if (!p) OkOrRaise(Invalid("padding: '", name, "' is not one of clamp, zero, min"));
  return *p;
}

MeshFamily FamilyOrRaise(const std::string& name) {
  if (name == "sigma_h") return MeshFamily::kCubeTriangulation;
  if (name == "sigma_d") return MeshFamily::kDiamondMesh;
  OkOrRaise(Invalid("family: '", name, "' is not sigma_h or sigma_d"));
  return MeshFamily::kCubeTriangulation;
}

py::dict Triangulated(const CArray<int64_t>& cubes, bool balance, bool every_cube_centre,
                      uint64_t max_cells) {
  CubeMesh mesh = CubesFromArray(cubes);
  absl::StatusOr<SimplexMesh> out;
  {
    py::gil_scoped_release release;
    // Checked once here: valid, then edge-balanced (made so, or checked),
    // so Triangulate need not check again.
    absl::Status st = ValidateCubeMesh(mesh);
    if (st.ok() && balance) {
      absl::StatusOr<CubeMesh> balanced = BalancedWithin(mesh, Connectivity::kEdge, 0);
      st = balanced.status();
      if (st.ok()) mesh = *std::move(balanced);
    } else if (st.ok()) {
      if (std::optional<std::string> bad = FindUnbalancedPair(mesh, Connectivity::kEdge)) {
        st = Invalid("cubes: not edge-balanced (triangulate with balance=True): ", *bad);
      }
    }
    if (st.ok()) {
      const int d = mesh.dim;
      CountEstimate n{SimplexCountBound(d, mesh.cubes.size()), CountEstimate::kAtMost};
      const cli::CellLimit limit = CellLimitOf(max_cells, cli::SimplexBytes(d));
      if (n.count > limit.cells) {
        n = {static_cast<uint64_t>(ClosedFormSimplexCount(mesh, every_cube_centre)),
             CountEstimate::kExact};
      }
      st = cli::CheckCellLimit(absl::StrCat("triangulating ", mesh.cubes.size(), " cubes (dim ",
                                            d, ")"),
                               n, "simplices", limit);
    }
    if (st.ok()) {
      TriangulateOptions options;
      options.refine_every_cube_centre = every_cube_centre;
      options.validate = false;
      out = Triangulate(mesh, options);
    } else {
      out = st;
    }
  }
  py::dict d = MeshToDict(ValueOrRaise(std::move(out)));
  d["num_cubes"] = mesh.cubes.size();
  return d;
}

py::dict Check(int dim, int grid, const CArray<uint32_t>& vertices,
               const CArray<int32_t>& simplices, const CArray<uint8_t>& level,
               const CArray<uint8_t>& diamond_class) {
  const SimplexMesh m = MeshFromArrays(dim, grid, vertices, simplices, level, diamond_class);
  auto message = [](const absl::Status& st) {
    return st.ok() ? py::object(py::none()) : py::object(py::str(std::string(st.message())));
  };
  absl::Status conforming, orientation, volume;
  int shapes = -1;
  int64_t valence = -1, diamonds = -1;
  {
    py::gil_scoped_release release;
    conforming = CheckConforming(m);
    orientation = CheckOrientation(m);
    volume = CheckVolume(m);
    if (conforming.ok()) {
      shapes = CountShapeClasses(m);
      valence = MaxValence(m);
      if (m.diamond_class.size() == m.num_simplices()) diamonds = CountDiamonds(m);
    }
  }
  py::dict out;
  out["conforming"] = message(conforming);
  out["orientation"] = message(orientation);
  out["volume"] = message(volume);
  out["shape_classes"] = shapes;
  out["max_valence"] = valence;
  out["diamonds"] = diamonds;
  return out;
}

void WriteMesh(const std::string& path, const std::string& format, int dim, int grid,
               const CArray<uint32_t>& vertices, const CArray<int32_t>& simplices,
               const CArray<uint8_t>& level, const CArray<uint8_t>& diamond_class,
               std::optional<CArray<float>> values, bool ascii) {
  const SimplexMesh m = MeshFromArrays(dim, grid, vertices, simplices, level, diamond_class);
  std::vector<float> point_values;
  if (values) point_values.assign(values->data(), values->data() + values->size());
  absl::Status st;
  {
    py::gil_scoped_release release;
    std::ostringstream os;
    if (format == "vtu") {
      VtuOptions options;
      if (ascii) options.encoding = VtuOptions::Encoding::kAscii;
      st = WriteVtu(m, os, values ? &point_values : nullptr, options);
    } else if (format == "simplices") {
      WriteSimplices(m, os);
    } else {
      st = Invalid("format: '", format, "' is not vtu or simplices");
    }
    if (st.ok()) {
      std::ofstream file(path, std::ios::binary | std::ios::trunc);
      const std::string bytes = std::move(os).str();
      file.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
      file.close();
      if (!file) st = absl::PermissionDeniedError(absl::StrCat(path, ": cannot be written"));
    }
  }
  OkOrRaise(st);
}

py::bytes Encode(int dim, int grid, const CArray<uint32_t>& vertices,
                 const CArray<int32_t>& simplices, const CArray<uint8_t>& level,
                 const CArray<uint8_t>& diamond_class, const std::string& family) {
  DiamondFile file;
  file.family = FamilyOrRaise(family);
  const SimplexMesh m = MeshFromArrays(dim, grid, vertices, simplices, level, diamond_class);
  absl::StatusOr<DiamondRecords> records;
  std::string bytes;
  {
    py::gil_scoped_release release;
    records = EncodeSimplices(m);
    if (records.ok()) {
      file.records = *std::move(records);
      bytes = SerializeDiamonds(file);
    }
  }
  if (!records.ok()) RaiseStatus(records.status());
  return py::bytes(bytes);
}

py::tuple Decode(const py::bytes& data, uint64_t max_cells) {
  const std::string_view bytes = data;
  absl::StatusOr<DiamondFile> file;
  SimplexMesh mesh;
  {
    py::gil_scoped_release release;
    file = ParseDiamonds(bytes, "the bytes");
    if (file.ok()) {
      const DiamondRecords& r = file->records;
      const CountEstimate n{static_cast<uint64_t>(CountSimplices(r, 0, r.size())),
                            CountEstimate::kExact};
      absl::Status st = CheckFits(absl::StrCat("decoding ", r.size(), " diamonds (dim ", r.dim, ")"),
                                  n, "simplices", max_cells, cli::SimplexBytes(r.dim));
      if (st.ok() && n.count * (r.dim + 1) >= (uint64_t{1} << 32)) {
        st = absl::ResourceExhaustedError(absl::StrCat(
            "decoding: ", n.count, " simplices have 2^32 corners or more, an indexed mesh's limit"));
      }
      if (st.ok()) {
        mesh = DecodeToMesh(r);
      } else {
        file = st;
      }
    }
  }
  const DiamondFile& f = ValueOrRaise(std::move(file));
  return py::make_tuple(MeshToDict(std::move(mesh)),
                        f.family == MeshFamily::kDiamondMesh ? "sigma_d" : "sigma_h");
}

py::tuple Isosurface(int dim, int grid, const CArray<uint32_t>& vertices,
                     const CArray<int32_t>& simplices, const CArray<float>& values, double iso,
                     bool check) {
  const SimplexMesh m = MeshFromArrays(dim, grid, vertices, simplices, CArray<uint8_t>(),
                                       CArray<uint8_t>());
  std::vector<float> v(values.data(), values.data() + values.size());
  absl::StatusOr<TriangleMesh> surface;
  absl::Status watertight;
  {
    py::gil_scoped_release release;
    surface = ExtractIsosurface(m, v, iso);
    if (surface.ok() && check) watertight = CheckWatertight(*surface);
  }
  TriangleMesh s = ValueOrRaise(std::move(surface));
  OkOrRaise(watertight);
  const auto np = static_cast<py::ssize_t>(s.num_points());
  const auto nc = static_cast<py::ssize_t>(s.num_cells());
  return py::make_tuple(TakeArray<double>(std::move(s.points), {np, 3}),
                        TakeArray<int32_t>(std::move(s.triangles), {nc, s.dim}));
}

py::dict AdaptiveMesh(const CArray<float>& volume, double error, bool relative,
                      const std::string& method, const std::string& padding) {
  const ScalarField f = FieldFromVolume(volume);
  const Padding pad = PaddingOrRaise(padding);
  std::optional<Table1Stage> stage;
  if (method == "sigma_h") stage = Table1Stage::kSigmaH;
  if (method == "sigma_d") stage = Table1Stage::kSigmaDExtract;
  if (method == "sigma_p") stage = Table1Stage::kSigmaP;
  if (!stage) OkOrRaise(Invalid("method: '", method, "' is not sigma_h, sigma_d or sigma_p"));
  if (!(error >= 0) || !std::isfinite(error)) {
    OkOrRaise(Invalid("error: ", error, " is not a finite number >= 0"));
  }
  SimplexMesh mesh;
  std::vector<float> values;
  int N = 0;
  absl::Status st;
  {
    py::gil_scoped_release release;
    absl::StatusOr<ScalarField> grid = ToVertexGrid(f, pad, &N);
    st = grid.status();
    if (st.ok() && N < 1) st = Invalid("volume: a vertex grid of level ", N, "; it needs 3 samples on some axis");
    if (st.ok()) {
      const double epsilon = relative ? error * grid->range().span() : error;
      Table1Pipeline pipeline(*grid, N, epsilon);
      const std::vector<Table1Stage> stages =
          *stage == Table1Stage::kSigmaDExtract
              ? std::vector<Table1Stage>{Table1Stage::kSigmaDRefine, *stage}
              : std::vector<Table1Stage>{Table1Stage::kRefineCubes, Table1Stage::kBalance, *stage};
      for (Table1Stage s : stages) {
        if (st.ok()) st = pipeline.Run(s);
      }
      if (st.ok()) {
        const Table1Outputs& o = pipeline.outputs();
        mesh = *stage == Table1Stage::kSigmaH ? o.sigma_h
               : *stage == Table1Stage::kSigmaP ? o.sigma_p : o.sigma_d;
        values = FieldAtVertices(*grid, N, mesh);
      }
    }
  }
  OkOrRaise(st);
  const auto nv = static_cast<py::ssize_t>(values.size());
  py::dict out = MeshToDict(std::move(mesh));
  out["values"] = TakeArray<float>(std::move(values), {nv});
  out["N"] = N;
  return out;
}

std::string Table1(const CArray<float>& volume, std::optional<double> error, bool relative,
                   std::optional<int64_t> target_cubes, std::optional<double> iso,
                   const std::string& padding) {
  const ScalarField f = FieldFromVolume(volume);
  const Padding pad = PaddingOrRaise(padding);
  Table1Options options;
  if (error) (relative ? options.relative_epsilon : options.epsilon) = *error;
  options.target_cubes = target_cubes;
  options.iso = iso;
  absl::StatusOr<Table1Report> report;
  {
    py::gil_scoped_release release;
    absl::StatusOr<ScalarField> grid = ToVertexGrid(f, pad);
    absl::Status st = grid.ok() ? ValidateTable1Options(options, f.dim) : grid.status();
    report = st.ok() ? RunTable1(*grid, options) : absl::StatusOr<Table1Report>(st);
  }
  Table1Context context;
  context.source = "numpy";
  context.type = "float32";
  context.volume_shape = ShapeToString(f);
  context.volume_samples = f.SampleCount();
  context.padding = padding;
  return Table1Json(ValueOrRaise(std::move(report)), context).dump();
}

// DiamondHierarchy for Python: refine and coarsen by centres, refine to a
// field's error, the mesh and its encoding.
// Every method runs with the GIL released and the hierarchy's mutex held
// (taken only after the release, so no thread waits for it holding the
// GIL): threads may share a Hierarchy.
class PyHierarchy {
 public:
  PyHierarchy(int dim, int level) : h_(ValueOrRaise(DiamondHierarchy::Create(dim, level))) {}

  int dim() const { return h_.dim(); }
  int level() const { return h_.grid(); }
  size_t num_refined() {
    py::gil_scoped_release release;
    std::lock_guard<std::mutex> lock(mu_);
    return h_.num_refined();
  }

  // Each row of centres in turn (stopping at the first error); returns the
  // diamonds refined in all.
  size_t Refine(const CArray<int64_t>& centres) {
    const std::vector<Point> points = Centres(centres);
    size_t refined = 0;
    absl::Status st;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mu_);
      for (const Point& c : points) {
        absl::StatusOr<std::vector<Point>> r = h_.Refine(c);
        st = r.status();
        if (!st.ok()) break;
        refined += r->size();
      }
    }
    OkOrRaise(st);
    return refined;
  }
  void Coarsen(const CArray<int64_t>& centres) {
    const std::vector<Point> points = Centres(centres);
    absl::Status st;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mu_);
      for (const Point& c : points) {
        st = h_.Coarsen(c);
        if (!st.ok()) break;
      }
    }
    OkOrRaise(st);
  }
  size_t RefineToError(const CArray<float>& volume, double error, bool relative,
                       const std::string& padding) {
    const ScalarField f = FieldFromVolume(volume);
    if (f.dim != h_.dim()) {
      OkOrRaise(Invalid("field: dim ", f.dim, " for a hierarchy of dim ", h_.dim()));
    }
    if (!(error >= 0) || !std::isfinite(error)) {
      OkOrRaise(Invalid("error: ", error, " is not a finite number >= 0"));
    }
    size_t before = 0;
    absl::Status st;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mu_);
      before = h_.num_refined();
      absl::StatusOr<ScalarField> grid = ToVertexGridAtLevel(f, h_.grid() - 1, PaddingOrRaiseNoGil(padding, st));
      if (st.ok()) st = grid.status();
      if (st.ok()) {
        const double epsilon = relative ? error * grid->range().span() : error;
        absl::StatusOr<DiamondHierarchy> by_error = RefineDiamondsByError(*grid, h_.grid() - 1, epsilon);
        st = by_error.status();
        if (st.ok()) {
          std::vector<Point> refined = h_.RefinedCentres();
          const std::vector<Point> more = by_error->RefinedCentres();
          refined.insert(refined.end(), more.begin(), more.end());
          absl::StatusOr<DiamondHierarchy> merged =
              DiamondHierarchy::FromRefined(h_.dim(), h_.grid(), refined);
          st = merged.status();
          if (st.ok()) h_ = *std::move(merged);
        }
      }
    }
    OkOrRaise(st);
    return num_refined() - before;
  }
  py::dict Mesh() {
    SimplexMesh m;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mu_);
      m = DecodeToMesh(h_.Encode());
    }
    return MeshToDict(std::move(m));
  }
  py::bytes Encode() {
    std::string bytes;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mu_);
      DiamondFile file;
      file.family = MeshFamily::kDiamondMesh;
      file.records = h_.Encode();
      bytes = SerializeDiamonds(file);
    }
    return py::bytes(bytes);
  }

 private:
  static Padding PaddingOrRaiseNoGil(const std::string& name, absl::Status& st) {
    const std::optional<Padding> p = ParsePadding(name);
    if (!p) st = Invalid("padding: '", name, "' is not one of clamp, zero, min");
    return p.value_or(Padding::kClamp);
  }
  std::vector<Point> Centres(const CArray<int64_t>& centres) const {
    const int d = h_.dim();
    if (centres.ndim() != 2 || centres.shape(1) != d) {
      OkOrRaise(Invalid("centres: expected an (n, ", d, ") array of grid points"));
    }
    const int64_t side = int64_t{1} << h_.grid();
    std::vector<Point> out(centres.shape(0));
    const int64_t* row = centres.data();
    for (size_t i = 0; i < out.size(); ++i, row += d) {
      for (int k = 0; k < d; ++k) {
        if (row[k] < 0 || row[k] > side) {
          OkOrRaise(Invalid("centres[", i, "]: coordinate ", row[k], " is outside [0, 2^",
                            h_.grid(), "]"));
        }
        out[i][k] = static_cast<uint32_t>(row[k]);
      }
    }
    return out;
  }
  std::mutex mu_;
  DiamondHierarchy h_;  // dim and grid never change; the rest under mu_
};

}  // namespace

void RegisterOffline(py::module_& m) {
  m.def("generate", [](int dim, const std::string& kind, int level, uint64_t seed,
                       uint64_t max_cells) {
    const std::optional<GeneratorKind> k = ParseGeneratorKind(kind);
    if (!k) OkOrRaise(Invalid("kind: '", kind, "' is not one of uniform, sphere, point, random"));
    if (!IsSupportedDim(dim)) OkOrRaise(Invalid("dim ", dim, " is outside [", kMinDim, ", ", kMaxDim, "]"));
    if (level < 0 || level > MaxLevel(dim)) {
      OkOrRaise(Invalid("level ", level, " is outside [0, ", MaxLevel(dim), "] for dim ", dim));
    }
    absl::StatusOr<CubeMesh> mesh;
    {
      py::gil_scoped_release release;
      absl::Status st = CheckFits(
          absl::StrCat("generate(", dim, ", \"", kind, "\", ", level, ")"),
          EstimateGeneratedCubes(dim, *k, level, seed), "cubes", max_cells,
          cli::kGenerateBytesPerCube);
      mesh = st.ok() ? GenerateCubeMesh(dim, *k, level, seed) : absl::StatusOr<CubeMesh>(st);
    }
    return CubesToArray(ValueOrRaise(std::move(mesh)));
  });
  m.def("balance", [](const CArray<int64_t>& cubes, const std::string& connect,
                      uint64_t max_cells) {
    CubeMesh mesh = CubesFromArray(cubes);
    const Connectivity c = ConnectivityOrRaise(connect);
    absl::StatusOr<CubeMesh> out;
    {
      py::gil_scoped_release release;
      absl::Status st = ValidateCubeMesh(mesh);
      out = st.ok() ? BalancedWithin(mesh, c, max_cells) : absl::StatusOr<CubeMesh>(st);
    }
    return CubesToArray(ValueOrRaise(std::move(out)));
  });
  m.def("is_balanced", [](const CArray<int64_t>& cubes, const std::string& connect) {
    const CubeMesh mesh = CubesFromArray(cubes);
    const Connectivity c = ConnectivityOrRaise(connect);
    OkOrRaise(ValidateCubeMesh(mesh));
    return IsBalanced(mesh, c);
  });
  m.def("read_cubes", [](const std::string& path) {
    std::ifstream in(path);
    if (!in) OkOrRaise(absl::NotFoundError(absl::StrCat(path, ": cannot be opened")));
    absl::StatusOr<CubeMesh> mesh;
    {
      py::gil_scoped_release release;
      mesh = ReadCubes(in, path);
    }
    return CubesToArray(ValueOrRaise(std::move(mesh)));
  });
  m.def("write_cubes", [](const std::string& path, const CArray<int64_t>& cubes) {
    const CubeMesh mesh = CubesFromArray(cubes);
    std::ofstream out(path, std::ios::trunc);
    WriteCubes(mesh, out);
    out.close();
    if (!out) OkOrRaise(absl::PermissionDeniedError(absl::StrCat(path, ": cannot be written")));
  });
  m.def("triangulate", &Triangulated);
  m.def("check", &Check);
  m.def("write_mesh", &WriteMesh);
  m.def("encode", &Encode);
  m.def("decode", &Decode);
  m.def("isosurface", &Isosurface);
  m.def("adaptive_mesh", &AdaptiveMesh);
  m.def("table1", &Table1);
  m.def("max_level", [](int dim) {
    if (!IsSupportedDim(dim)) OkOrRaise(Invalid("dim ", dim, " is outside [", kMinDim, ", ", kMaxDim, "]"));
    return MaxLevel(dim);
  });
  py::class_<PyHierarchy>(m, "Hierarchy")
      .def(py::init<int, int>())
      .def_property_readonly("dim", &PyHierarchy::dim)
      .def_property_readonly("level", &PyHierarchy::level)
      .def_property_readonly("num_refined", &PyHierarchy::num_refined)
      .def("refine", &PyHierarchy::Refine)
      .def("coarsen", &PyHierarchy::Coarsen)
      .def("refine_to_error", &PyHierarchy::RefineToError)
      .def("mesh", &PyHierarchy::Mesh)
      .def("encode", &PyHierarchy::Encode);
}

}  // namespace diamesh::python
