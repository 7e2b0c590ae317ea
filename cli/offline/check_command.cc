// diamesh check --mesh M.simplices|M.diamonds [--cubes C.cubes]
//
// One line per check, PASS or FAIL with its figures; exit 1 if any failed.
// A .diamonds mesh is decoded first and also gets the checks "diamonds"
// (one record per diamond of the decoded mesh) and, for a diamond mesh,
// "hierarchy" (its records are the mesh of a hierarchy of diamonds).
#include <memory>
#include <optional>
#include <string>

#include "absl/container/flat_hash_set.h"
#include "absl/strings/str_cat.h"
#include "cli/commands.h"
#include "cli/file_io.h"
#include "core/cubes/balance.h"
#include "core/encoding/diamond_encoding.h"
#include "core/encoding/diamond_file.h"
#include "core/hierarchy/diamond_hierarchy.h"
#include "core/validate/validate.h"
#include "fmt/core.h"

namespace diamesh::cli {
namespace {

struct CheckFlags {
  std::string mesh;
  std::string cubes;
};

class Report {
 public:
  void Line(bool pass, std::string_view name, std::string_view detail) {
    fmt::print("{} {:<14} {}\n", pass ? "PASS" : "FAIL", name, detail);
    ++checks_;
    if (!pass) ++failed_;
  }
  void Status(std::string_view name, const absl::Status& st, std::string_view ok_detail) {
    Line(st.ok(), name, st.ok() ? std::string(ok_detail) : std::string(st.message()));
  }
  int Finish() const {
    if (failed_ == 0) {
      fmt::print("all {} checks passed\n", checks_);
      return kExitOk;
    }
    fmt::print("{} of {} checks failed\n", failed_, checks_);
    return kExitCheckFailed;
  }

 private:
  int checks_ = 0;
  int failed_ = 0;
};

// The first simplex whose vertices are all the same point, or -1.
int64_t FindPointSimplex(const SimplexMesh& m) {
  for (size_t t = 0; t < m.num_simplices(); ++t) {
    const uint32_t* s = m.simplex(t);
    bool same = true;
    for (int j = 1; j <= m.dim && same; ++j) {
      for (int k = 0; k < m.dim && same; ++k) {
        same = m.coords[size_t{s[j]} * m.dim + k] == m.coords[size_t{s[0]} * m.dim + k];
      }
    }
    if (same) return static_cast<int64_t>(t);
  }
  return -1;
}

// The distinct diamonds owning simplices, from the spine midpoints, as
// CountDiamonds (validate.h) but summing the spine ends in 64 bits: with
// grid 31 in dim 2 the sum of two coordinates can reach 2^32, which
// CountDiamonds's uint32 sum wraps.
int64_t CountDiamondCentres(const SimplexMesh& mesh) {
  const int d = mesh.dim;
  absl::flat_hash_set<uint64_t> centres;
  for (size_t t = 0; t < mesh.num_simplices(); ++t) {
    const uint32_t* s = mesh.simplex(t);
    const int end = d - mesh.diamond_class[t];
    Point mid{};
    for (int k = 0; k < d; ++k) {
      mid[k] = static_cast<uint32_t>((uint64_t{mesh.coords[size_t{s[0]} * d + k]} +
                                      mesh.coords[size_t{s[end]} * d + k]) / 2);
    }
    centres.insert(PackPoint(d, mid));
  }
  return static_cast<int64_t>(centres.size());
}

int RunCheck(const CheckFlags& o) {
  std::optional<DiamondFile> diamonds;
  absl::StatusOr<SimplexMesh> mesh;
  if (IsDiamondsPath(o.mesh)) {
    absl::StatusOr<DiamondFile> file = ReadDiamondsFile(o.mesh);
    if (!file.ok()) return ReportError(file.status());
    diamonds = std::move(*file);
    mesh = DecodeToMesh(diamonds->records);
  } else {
    mesh = ReadSimplicesFile(o.mesh);
    if (!mesh.ok()) return ReportError(mesh.status());
  }
  std::optional<CubeMesh> cubes;
  if (!o.cubes.empty()) {
    absl::StatusOr<CubeMesh> c = ReadCubesFile(o.cubes);
    if (!c.ok()) return ReportError(c.status());
    if (c->dim != mesh->dim) {
      return ReportError(absl::InvalidArgumentError(
          absl::StrCat("'", o.cubes, "' has dim ", c->dim, " but '", o.mesh,
                       "' has dim ", mesh->dim)));
    }
    cubes = std::move(*c);
  }
  const int d = mesh->dim;
  const size_t ns = mesh->num_simplices();
  if (diamonds) {
    fmt::print("{}: {}, dim {}, grid {}, {} records, decoded to {} vertices, {} simplices\n",
               o.mesh,
               diamonds->family == MeshFamily::kDiamondMesh ? "diamond mesh"
                                                            : "cube triangulation",
               d, mesh->grid, diamonds->records.size(), mesh->num_vertices(), ns);
  } else {
    fmt::print("{}: dim {}, grid {}, {} vertices, {} simplices\n", o.mesh, d, mesh->grid,
               mesh->num_vertices(), ns);
  }
  Report report;
  if (diamonds) {
    const size_t records = diamonds->records.size();
    const int64_t counted = CountDiamondCentres(*mesh);
    report.Line(counted == static_cast<int64_t>(records), "diamonds",
                absl::StrCat(counted, " diamonds own simplices, ",
                             counted == static_cast<int64_t>(records) ? "=" : "!=", " ",
                             records, " records"));
    if (diamonds->family == MeshFamily::kDiamondMesh) {
      absl::StatusOr<DiamondHierarchy> h = DiamondHierarchy::FromRecords(diamonds->records);
      report.Line(h.ok(), "hierarchy",
                  h.ok() ? absl::StrCat("the mesh of a hierarchy with ", h->num_refined(),
                                        " refined diamonds")
                         : std::string(h.status().message()));
    }
  }
  report.Status("conforming", CheckConforming(*mesh),
                "every interior facet is shared by exactly two simplices");
  report.Status("orientation", CheckOrientation(*mesh),
                "every simplex is positively oriented (exact det > 0)");
  report.Status("volume", CheckVolume(*mesh), "the signed volumes sum to exactly 1");
  if (const int64_t t = FindPointSimplex(*mesh); t >= 0) {
    report.Line(false, "shape classes",
                absl::StrCat("simplex ", t, " collapses to a point"));
  } else {
    const int classes = CountShapeClasses(*mesh);
    report.Line(classes <= d, "shape classes",
                absl::StrCat(classes, classes <= d ? " <= " : " > ", "d = ", d));
  }
  const int64_t valence = MaxValence(*mesh);
  const int64_t bound = Factorial(d) << d;
  report.Line(valence <= bound, "max valence",
              absl::StrCat(valence, valence <= bound ? " <= " : " > ", "2^d d! = ", bound));
  if (cubes) {
    const size_t n = cubes->cubes.size();
    const absl::Status valid = ValidateCubeMesh(*cubes);
    report.Status("cube mesh", valid, absl::StrCat(n, " cubes tile the domain"));
    if (valid.ok()) {
      const std::optional<std::string> bad = FindUnbalancedPair(*cubes, Connectivity::kEdge);
      report.Line(!bad, "edge-balanced", bad ? *bad : "neighbours differ by at most one level");
    }
    const int64_t lo = static_cast<int64_t>(n) * Factorial(d);
    report.Status("theorem 5.1", CheckTheorem51(*mesh, n),
                  absl::StrCat("|C| d! = ", lo, " <= ", ns, " <= |C| 2^d d! = ", lo << d));
  }
  return report.Finish();
}

}  // namespace

Command AddCheckCommand(CLI::App& app) {
  auto o = std::make_shared<CheckFlags>();
  CLI::App* sub = app.add_subcommand(
      "check", "Check a triangulation: conformity, volume, shapes, valence, Theorem 5.1");
  sub->add_option("--mesh", o->mesh, "the .simplices or .diamonds file")->required();
  sub->add_option("--cubes", o->cubes, "the .cubes mesh it triangulates");
  return {sub, [o] { return RunCheck(*o); }};
}

}  // namespace diamesh::cli
