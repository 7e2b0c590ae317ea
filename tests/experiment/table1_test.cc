#include "experiment/table1.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "core/field/synthetic_fields.h"
#include "core/grid/hypercube.h"
#include "core/validate/validate.h"
#include "experiment/table1_pipeline.h"
#include "experiment/table1_report.h"
#include "nlohmann/json.hpp"

namespace diamesh {
namespace {

ScalarField Field(SyntheticKind kind, int d, int N) {
  absl::StatusOr<ScalarField> f = SampleSynthetic(kind, d, N);
  EXPECT_TRUE(f.ok()) << f.status();
  return f.ok() ? *std::move(f) : ScalarField{};
}

Table1Options Relative(double fraction) {
  Table1Options o;
  o.relative_epsilon = fraction;
  return o;
}

struct Case {
  SyntheticKind kind;
  int d;
  int N;
  double relative;
};

std::string Name(const Case& c) {
  return std::string(SyntheticKindName(c.kind)) + " " + std::to_string(c.d) + "D N=" +
         std::to_string(c.N);
}

const Case kCases[] = {
    {SyntheticKind::kTorus, 2, 6, 0.01},         {SyntheticKind::kSphere, 2, 5, 0.02},
    {SyntheticKind::kMarschnerLobb, 3, 5, 0.05}, {SyntheticKind::kHydrogen, 3, 5, 0.02},
    {SyntheticKind::kSphere, 4, 3, 0.05},
};

// Every check passes, and the rows satisfy what the paper and the
// constructions say about them.
TEST(RunTable1Test, EveryCheckPassesAndTheRowsAgree) {
  for (const Case& c : kCases) {
    SCOPED_TRACE(Name(c));
    const ScalarField field = Field(c.kind, c.d, c.N);
    Table1Options options = Relative(c.relative);
    options.keep_meshes = true;
    absl::StatusOr<Table1Report> r = RunTable1(field, options);
    ASSERT_TRUE(r.ok()) << r.status();
    for (const Table1Check& check : r->checks) {
      EXPECT_TRUE(check.status.ok()) << check.mesh << " " << check.what << ": " << check.status;
    }
    EXPECT_TRUE(r->pass());
    EXPECT_EQ(r->dim, c.d);
    EXPECT_EQ(r->N, c.N);
    EXPECT_EQ(r->samples, field.SampleCount());
    EXPECT_DOUBLE_EQ(r->epsilon, c.relative * field.range().span());

    std::vector<std::string> keys;
    for (const Table1Row& row : r->rows) keys.push_back(row.key);
    std::vector<std::string> want = {"C", "sigma_h", "sigma_h_centres"};
    if (c.d == 3) want.push_back("sigma_p");
    want.push_back("sigma_d");
    EXPECT_EQ(keys, want);

    const int d = c.d;
    const Table1Row& cubes = *r->FindRow("C");
    const Table1Row& h = *r->FindRow("sigma_h");
    const Table1Row& hv = *r->FindRow("sigma_h_centres");
    const Table1Row& sd = *r->FindRow("sigma_d");
    ASSERT_TRUE(r->meshes.has_value());
    const CubeMesh& C = r->meshes->cubes;
    EXPECT_EQ(cubes.primitives, static_cast<int64_t>(C.cubes.size()));
    EXPECT_GE(cubes.primitives, r->cubes_before_balance);
    EXPECT_EQ(cubes.bytes, 9 * cubes.primitives);
    // Sigma_h's simplices: the closed form, within Theorem 5.1's bounds.
    EXPECT_EQ(h.simplices, ClosedFormSimplexCount(C, false));
    EXPECT_EQ(hv.simplices, ClosedFormSimplexCount(C, true));
    EXPECT_GE(h.simplices, cubes.primitives * Factorial(d));
    EXPECT_LE(h.simplices, (cubes.primitives * Factorial(d)) << d);
    EXPECT_GT(hv.simplices, h.simplices);
    // Vertices: C's corners plus the new refined-diamond centres.
    EXPECT_EQ(h.vertices, cubes.vertices + h.new_vertices);
    EXPECT_EQ(hv.vertices, cubes.vertices + hv.new_vertices);
    EXPECT_GE(h.refined, h.new_vertices);
    // Sigma_d: every refined diamond's centre, plus the domain's corners.
    EXPECT_EQ(sd.vertices, sd.refined + (int64_t{1} << d));
    for (const Table1Row* row : {&h, &hv, &sd}) {
      EXPECT_LE(row->primitives, row->simplices) << row->key;
      EXPECT_GT(row->bytes, 0) << row->key;
      EXPECT_EQ(row->explicit_bytes, 4 * row->simplices * (d + 1) + 4 * row->vertices * d);
    }
    // The kept meshes are the rows' meshes, with a value per vertex.
    ASSERT_EQ(r->meshes->simplicial.size(), r->rows.size() - 1);
    for (size_t i = 0; i < r->meshes->simplicial.size(); ++i) {
      const Table1Mesh& m = r->meshes->simplicial[i];
      const Table1Row& row = r->rows[i + 1];
      EXPECT_EQ(m.key, row.key);
      EXPECT_EQ(static_cast<int64_t>(m.mesh.num_vertices()), row.vertices);
      EXPECT_EQ(static_cast<int64_t>(m.mesh.num_simplices()), row.simplices);
      EXPECT_EQ(m.values.size(), m.mesh.num_vertices());
      EXPECT_EQ(m.mesh.level.size(), m.mesh.num_simplices()) << m.key;
    }
  }
}

TEST(RunTable1Test, SameInputsSameRows) {
  const ScalarField field = Field(SyntheticKind::kHydrogen, 3, 4);
  absl::StatusOr<Table1Report> a = RunTable1(field, Relative(0.03));
  absl::StatusOr<Table1Report> b = RunTable1(field, Relative(0.03));
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->rows.size(), b->rows.size());
  for (size_t i = 0; i < a->rows.size(); ++i) {
    EXPECT_EQ(a->rows[i].vertices, b->rows[i].vertices);
    EXPECT_EQ(a->rows[i].simplices, b->rows[i].simplices);
    EXPECT_EQ(a->rows[i].bytes, b->rows[i].bytes);
  }
  EXPECT_FALSE(a->meshes.has_value());  // not kept unless asked
}

TEST(RunTable1Test, AbsoluteEpsilonIsTheRelativeOneTimesTheSpan) {
  const ScalarField field = Field(SyntheticKind::kMarschnerLobb, 3, 4);
  Table1Options absolute;
  absolute.epsilon = 0.05 * field.range().span();
  absl::StatusOr<Table1Report> a = RunTable1(field, absolute);
  absl::StatusOr<Table1Report> r = RunTable1(field, Relative(0.05));
  ASSERT_TRUE(a.ok() && r.ok());
  EXPECT_EQ(a->epsilon, r->epsilon);
  EXPECT_NEAR(a->epsilon_fraction, 0.05, 1e-12);
  EXPECT_EQ(a->FindRow("sigma_h")->simplices, r->FindRow("sigma_h")->simplices);
}

// The search lands within 1% of the target, or says why not.
TEST(RunTable1Test, TargetCubesWithinOnePercentOrSaysWhy) {
  for (const Case& c : {kCases[0], kCases[2], kCases[4]}) {
    const ScalarField field = Field(c.kind, c.d, c.N);
    for (int64_t target : {int64_t{300}, int64_t{1000}}) {
      SCOPED_TRACE(Name(c) + " target " + std::to_string(target));
      Table1Options options;
      options.target_cubes = target;
      absl::StatusOr<Table1Report> r = RunTable1(field, options);
      ASSERT_TRUE(r.ok()) << r.status();
      ASSERT_TRUE(r->search.has_value());
      EXPECT_EQ(r->target_cubes, target);
      EXPECT_EQ(r->epsilon, r->search->epsilon);
      const int64_t cubes = r->FindRow("C")->primitives;
      EXPECT_EQ(cubes, r->search->cubes);
      if (r->search->within) {
        EXPECT_LE(std::abs(cubes - target), target / 100);
      } else {
        EXPECT_FALSE(r->search->note.empty());
      }
      EXPECT_EQ(r->stages.front().name, "epsilon search");
      EXPECT_TRUE(r->pass());
    }
  }
}

TEST(RunTable1Test, IsosurfacesOfConformingMeshesAreWatertight) {
  for (const Case& c : {kCases[0], kCases[3]}) {
    SCOPED_TRACE(Name(c));
    const ScalarField field = Field(c.kind, c.d, c.N);
    Table1Options options = Relative(c.relative);
    options.iso = c.kind == SyntheticKind::kHydrogen ? 0.1 : 0.0;
    options.keep_meshes = true;
    absl::StatusOr<Table1Report> r = RunTable1(field, options);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_TRUE(r->pass());
    ASSERT_EQ(r->surfaces.size(), r->rows.size());  // the simplicial meshes, then C
    EXPECT_EQ(r->surfaces.back().mesh, "C");
    for (const Table1Surface& s : r->surfaces) {
      EXPECT_GT(s.triangles, 0) << s.mesh;
      if (s.mesh != "C") {
        EXPECT_TRUE(s.watertight) << s.mesh << ": " << s.message;
      }
    }
    EXPECT_EQ(r->stages.back().name, "isosurface");
    for (const Table1Mesh& m : r->meshes->simplicial) {
      EXPECT_GT(m.surface.num_cells(), 0u) << m.key;
    }
    EXPECT_GT(r->meshes->cubes_surface.num_cells(), 0u);
  }
}

// Bad options and fields: INVALID_ARGUMENT naming what is wrong.
TEST(RunTable1Test, BadOptionsNameTheOption) {
  const ScalarField field = Field(SyntheticKind::kSphere, 3, 3);
  struct Bad {
    Table1Options options;
    std::string says;
  };
  std::vector<Bad> bad;
  bad.push_back({Table1Options{}, "exactly one of epsilon, relative_epsilon and target_cubes"});
  {
    Table1Options o;
    o.epsilon = 0.1;
    o.target_cubes = 100;
    bad.push_back({o, "got epsilon and target_cubes"});
  }
  {
    Table1Options o;
    o.epsilon = -1;
    bad.push_back({o, "Table1Options.epsilon"});
  }
  {
    Table1Options o;
    o.relative_epsilon = std::numeric_limits<double>::quiet_NaN();
    bad.push_back({o, "Table1Options.relative_epsilon"});
  }
  {
    Table1Options o;
    o.target_cubes = 0;
    bad.push_back({o, "Table1Options.target_cubes"});
  }
  {
    Table1Options o;
    o.target_cubes = 10;
    o.search_iterations = 2;
    bad.push_back({o, "Table1Options.search_iterations"});
  }
  {
    Table1Options o = Relative(0.1);
    o.iso = std::numeric_limits<double>::infinity();
    bad.push_back({o, "Table1Options.iso"});
  }
  for (const Bad& b : bad) {
    absl::StatusOr<Table1Report> r = RunTable1(field, b.options);
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << b.says;
    EXPECT_NE(r.status().message().find(b.says), std::string::npos) << r.status();
  }
  // Isosurfaces need dim 2 or 3.
  Table1Options iso = Relative(0.1);
  iso.iso = 0.0;
  absl::StatusOr<Table1Report> r4 = RunTable1(Field(SyntheticKind::kSphere, 4, 2), iso);
  EXPECT_EQ(r4.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r4.status().message().find("iso needs a field of dim 2 or 3"), std::string::npos)
      << r4.status();
}

TEST(RunTable1Test, FieldsOffTheVertexGridAreRefused) {
  absl::StatusOr<ScalarField> odd = MakeScalarField(3, {10, 10, 10, 1, 1, 1});
  ASSERT_TRUE(odd.ok());
  absl::StatusOr<Table1Report> r = RunTable1(*odd, Relative(0.1));
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("10x10x10"), std::string::npos) << r.status();
  absl::StatusOr<ScalarField> level0 = MakeScalarField(3, {2, 2, 2, 1, 1, 1});
  ASSERT_TRUE(level0.ok());
  r = RunTable1(*level0, Relative(0.1));
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("N >= 1"), std::string::npos) << r.status();
  EXPECT_EQ(*Table1GridLevel(Field(SyntheticKind::kSphere, 3, 4)), 4);
}

// The JSON printer's text parses, with the documented keys in order.
TEST(Table1ReportTest, JsonParsesWithTheDocumentedKeys) {
  const ScalarField field = Field(SyntheticKind::kHydrogen, 3, 5);
  Table1Options options;
  options.target_cubes = 2000;
  options.iso = 0.1;
  absl::StatusOr<Table1Report> r = RunTable1(field, options);
  ASSERT_TRUE(r.ok()) << r.status();
  Table1Context context;
  context.source = "synthetic \"hydrogen\"\n(dim 3)";  // escaped by the library
  context.type = "float32";
  context.volume_shape = ShapeToString(field);
  context.volume_samples = field.SampleCount();
  context.read_seconds = 0.25;
  context.outputs = {"a.vtu", "b.ply"};
  std::ostringstream text;
  PrintTable1Json(*r, context, text);
  const std::string line = text.str();
  ASSERT_FALSE(line.empty());
  EXPECT_EQ(line.back(), '\n');
  EXPECT_EQ(line.find('\n'), line.size() - 1) << "one line";
  const nlohmann::ordered_json j = nlohmann::ordered_json::parse(line);
  EXPECT_EQ(j, Table1Json(*r, context));
  std::vector<std::string> keys;
  for (const auto& item : j.items()) keys.push_back(item.key());
  EXPECT_EQ(keys, (std::vector<std::string>{
                      "source", "type", "dim", "volume_shape", "volume_samples", "N",
                      "grid_shape", "samples", "padding", "range", "epsilon", "epsilon_fraction",
                      "search", "cubes_before_balance", "rows", "stages", "pipeline_seconds",
                      "error_samples_per_second", "pipeline_samples_per_second", "checks",
                      "isosurface", "outputs", "pass"}));
  EXPECT_EQ(j["source"], context.source);
  EXPECT_EQ(j["padding"], "none");
  EXPECT_EQ(j["N"], 5);
  EXPECT_EQ(j["pass"], true);
  EXPECT_EQ(j["search"]["target_cubes"], 2000);
  EXPECT_EQ(j["outputs"], (nlohmann::json{"a.vtu", "b.ply"}));
  EXPECT_EQ(j["stages"].begin().key(), "read");
  EXPECT_DOUBLE_EQ(j["stages"]["read"].get<double>(), 0.25);
  ASSERT_EQ(j["rows"].size(), 5u);
  std::vector<std::string> row_keys;
  for (const auto& item : j["rows"][0].items()) row_keys.push_back(item.key());
  EXPECT_EQ(row_keys, (std::vector<std::string>{
                          "mesh", "label", "vertices", "primitives", "simplices", "refined",
                          "new_vertices", "build_seconds", "bytes", "bytes_kind",
                          "explicit_bytes", "text_bytes"}));
  EXPECT_EQ(j["rows"][0]["mesh"], "C");
  EXPECT_TRUE(j["rows"][0]["simplices"].is_null());
  EXPECT_TRUE(j["rows"][3]["primitives"].is_null());  // Sigma_p
  EXPECT_EQ(j["rows"][1]["simplices"], r->FindRow("sigma_h")->simplices);
  EXPECT_EQ(j["checks"].size(), r->checks.size());
  for (const auto& check : j["checks"]) EXPECT_EQ(check["pass"], true) << check;
  EXPECT_EQ(j["isosurface"]["surfaces"].size(), 5u);
  // The layout that line-oriented readers grep.
  EXPECT_NE(line.find("{\"mesh\": \"C\", \"label\": \"C\", \"vertices\": "), std::string::npos);
  EXPECT_NE(line.find("\"pass\": true}\n"), std::string::npos);
}

TEST(Table1ReportTest, TextEndsWithPassAndListsEveryCheck) {
  const ScalarField field = Field(SyntheticKind::kSphere, 4, 3);
  absl::StatusOr<Table1Report> r = RunTable1(field, Relative(0.05));
  ASSERT_TRUE(r.ok()) << r.status();
  Table1Context context;
  context.source = "synthetic sphere (dim 4)";
  std::ostringstream out;
  PrintTable1Text(*r, context, out);
  const std::string text = out.str();
  EXPECT_NE(text.find("Sigma_p:  absent (3D only)."), std::string::npos) << text;
  EXPECT_NE(text.find("grid:      N = 3, 6561 samples ((2^N + 1)^4)"), std::string::npos)
      << text;
  for (const Table1Check& c : r->checks) EXPECT_NE(text.find(c.what), std::string::npos);
  EXPECT_EQ(text.substr(text.size() - 5), "PASS\n");
}

// The stages run one at a time need their inputs, as the benchmark runs them.
TEST(Table1PipelineTest, StagesNeedTheirInputs) {
  const ScalarField field = Field(SyntheticKind::kMarschnerLobb, 3, 4);
  Table1Pipeline p(field, 4, 0.05);
  absl::Status st = p.Run(Table1Stage::kSigmaH);
  EXPECT_EQ(st.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(st.message().find("balance"), std::string::npos) << st;
  EXPECT_EQ(p.Run(Table1Stage::kSigmaDExtract).code(), absl::StatusCode::kFailedPrecondition);
  ASSERT_TRUE(p.Run(Table1Stage::kRefineCubes).ok());
  ASSERT_TRUE(p.Run(Table1Stage::kBalance).ok());
  ASSERT_TRUE(p.Run(Table1Stage::kSigmaH).ok());
  const size_t simplices = p.outputs().sigma_h.num_simplices();
  EXPECT_GT(simplices, 0u);
  // Again, reusing the memory: the same mesh.
  p.Release(Table1Stage::kSigmaH);
  EXPECT_EQ(p.outputs().sigma_h.num_simplices(), 0u);
  ASSERT_TRUE(p.Run(Table1Stage::kSigmaH).ok());
  EXPECT_EQ(p.outputs().sigma_h.num_simplices(), simplices);
  p.Release(Table1Stage::kBalance);
  EXPECT_EQ(p.Run(Table1Stage::kSigmaP).code(), absl::StatusCode::kFailedPrecondition);
  // Without cell data, as the benchmark times it.
  Table1Pipeline bare(field, 4, 0.05, {.cell_data = false});
  ASSERT_TRUE(bare.Run(Table1Stage::kRefineCubes).ok());
  ASSERT_TRUE(bare.Run(Table1Stage::kBalance).ok());
  ASSERT_TRUE(bare.Run(Table1Stage::kSigmaH).ok());
  EXPECT_TRUE(bare.outputs().sigma_h.level.empty());
  EXPECT_EQ(bare.outputs().sigma_h.num_simplices(), simplices);
}

}  // namespace
}  // namespace diamesh
