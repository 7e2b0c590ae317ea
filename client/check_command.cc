// diamesh check --mesh M.simplices [--cubes C.cubes]
//
// One line per check, PASS or FAIL with its figures; exit 1 if any failed.
#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "client/commands.h"
#include "client/file_io.h"
#include "core/balance.h"
#include "core/validate.h"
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

int RunCheck(const CheckFlags& o) {
  absl::StatusOr<SimplexMesh> mesh = ReadSimplicesFile(o.mesh);
  if (!mesh.ok()) return ReportError(mesh.status());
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
  fmt::print("{}: dim {}, grid {}, {} vertices, {} simplices\n", o.mesh, d, mesh->grid,
             mesh->num_vertices(), ns);
  Report report;
  report.Status("conforming", CheckConforming(*mesh),
                "every interior facet is shared by exactly two simplices");
  report.Status("volume", CheckVolume(*mesh), "the volumes sum to exactly 1");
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
  sub->add_option("--mesh", o->mesh, "the .simplices file")->required();
  sub->add_option("--cubes", o->cubes, "the .cubes mesh it triangulates");
  return {sub, [o] { return RunCheck(*o); }};
}

}  // namespace diamesh::cli
