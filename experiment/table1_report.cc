#include "experiment/table1_report.h"

#include <charconv>
#include <cmath>
#include <string_view>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "fmt/core.h"

namespace diamesh {
namespace {

using Json = nlohmann::ordered_json;

// The stages with the caller's read first, as printed.
std::vector<Table1StageTime> StagesWithRead(const Table1Report& report,
                                            const Table1Context& context) {
  std::vector<Table1StageTime> stages = {{"read", context.read_seconds}};
  stages.insert(stages.end(), report.stages.begin(), report.stages.end());
  return stages;
}

double PipelineSeconds(const std::vector<Table1StageTime>& stages) {
  double total = 0;
  for (const Table1StageTime& s : stages) {
    if (s.name != "epsilon search") total += s.seconds;
  }
  return total;
}

double StageSeconds(const Table1Report& report, std::string_view name) {
  for (const Table1StageTime& s : report.stages) {
    if (s.name == name) return s.seconds;
  }
  return 0;
}

double Rate(double samples, double seconds) { return seconds > 0 ? samples / seconds : 0; }

// The double whose shortest decimal form is the text: what a JSON number
// printed from it then shows.
double Parse(const std::string& text) {
  double v = 0;
  std::from_chars(text.data(), text.data() + text.size(), v);
  return v;
}
// A float sample as the float it is ("0.1", not the double 0.100000001...).
double FloatValue(float v) { return Parse(fmt::format("{}", v)); }
double Significant9(double v) { return Parse(fmt::format("{:.9g}", v)); }
double Micro(double seconds) { return std::round(seconds * 1e6) / 1e6; }

Json Nullable(int64_t v) { return v < 0 ? Json(nullptr) : Json(v); }

// JSON text by nlohmann::json (escaping, integers) in the one-line layout
// that nlohmann's dump() does not offer; floats in their shortest
// round-trip form without a ".0" on integral values, as before.
void WriteOneLine(const Json& j, std::string& out) {
  bool first = true;
  switch (j.type()) {
    case Json::value_t::object:
      out += '{';
      for (const auto& item : j.items()) {
        if (!first) out += ", ";
        first = false;
        out += Json(item.key()).dump();
        out += ": ";
        WriteOneLine(item.value(), out);
      }
      out += '}';
      break;
    case Json::value_t::array:
      out += '[';
      for (const Json& v : j) {
        if (!first) out += ", ";
        first = false;
        WriteOneLine(v, out);
      }
      out += ']';
      break;
    case Json::value_t::number_float: {
      const double v = j.get<double>();
      out += std::isfinite(v) ? fmt::format("{}", v) : "null";
      break;
    }
    default:
      out += j.dump();
  }
}

std::string Cell(int64_t v) { return v < 0 ? "-" : absl::StrCat(v); }

}  // namespace

Json Table1Json(const Table1Report& report, const Table1Context& context) {
  Json j;
  j["source"] = context.source;
  j["type"] = context.type;
  j["dim"] = report.dim;
  j["volume_shape"] = context.volume_shape;
  j["volume_samples"] = context.volume_samples;
  j["N"] = report.N;
  j["grid_shape"] = report.grid_shape;
  j["samples"] = report.samples;
  j["padding"] = context.padding.empty() ? "none" : context.padding;
  j["range"] = {{"min", FloatValue(report.range.min)}, {"max", FloatValue(report.range.max)}};
  j["epsilon"] = Significant9(report.epsilon);
  j["epsilon_fraction"] = Significant9(report.epsilon_fraction);
  if (report.search) {
    j["search"] = {{"target_cubes", report.target_cubes},
                   {"cubes", report.search->cubes},
                   {"evaluations", report.search->evaluations},
                   {"within_1_percent", report.search->within},
                   {"note", report.search->note}};
  }
  j["cubes_before_balance"] = report.cubes_before_balance;
  Json rows = Json::array();
  for (const Table1Row& r : report.rows) {
    rows.push_back({{"mesh", r.key},
                    {"label", r.label},
                    {"vertices", r.vertices},
                    {"primitives", Nullable(r.primitives)},
                    {"simplices", Nullable(r.simplices)},
                    {"refined", Nullable(r.refined)},
                    {"new_vertices", Nullable(r.new_vertices)},
                    {"build_seconds", Micro(r.build_seconds)},
                    {"bytes", r.bytes},
                    {"bytes_kind", r.bytes_kind},
                    {"explicit_bytes", Nullable(r.explicit_bytes)},
                    {"text_bytes", Nullable(r.text_bytes)}});
  }
  j["rows"] = std::move(rows);
  const std::vector<Table1StageTime> stages = StagesWithRead(report, context);
  Json stage_seconds = Json::object();
  for (const Table1StageTime& s : stages) stage_seconds[s.name] = Micro(s.seconds);
  j["stages"] = std::move(stage_seconds);
  const double pipeline = PipelineSeconds(stages);
  j["pipeline_seconds"] = Micro(pipeline);
  j["error_samples_per_second"] =
      std::llround(Rate(double(report.samples), StageSeconds(report, "error+C")));
  j["pipeline_samples_per_second"] = std::llround(Rate(double(report.samples), pipeline));
  Json checks = Json::array();
  for (const Table1Check& c : report.checks) {
    checks.push_back({{"mesh", c.mesh},
                      {"check", c.what},
                      {"pass", c.status.ok()},
                      {"message", std::string(c.status.message())}});
  }
  j["checks"] = std::move(checks);
  if (report.iso) {
    Json surfaces = Json::array();
    for (const Table1Surface& s : report.surfaces) {
      surfaces.push_back({{"mesh", s.mesh},
                          {"triangles", s.triangles},
                          {"vertices", s.vertices},
                          {"watertight", s.watertight},
                          {"open_interior_facets", s.open_interior}});
    }
    j["isosurface"] = {{"iso", *report.iso}, {"surfaces", std::move(surfaces)}};
  }
  j["outputs"] = context.outputs;
  j["pass"] = report.pass();
  return j;
}

void PrintTable1Json(const Table1Report& report, const Table1Context& context,
                     std::ostream& out) {
  std::string text;
  WriteOneLine(Table1Json(report, context), text);
  out << text << "\n";
}

void PrintTable1Text(const Table1Report& report, const Table1Context& context,
                     std::ostream& out) {
  const int d = report.dim;
  const std::vector<Table1StageTime> stages = StagesWithRead(report, context);
  const double pipeline = PipelineSeconds(stages);
  const double error_rate = Rate(double(report.samples), StageSeconds(report, "error+C"));
  const std::string simplex_name = d == 3 ? "tetrahedra" : d == 2 ? "triangles" : "simplices";
  const Table1Row* c_row = report.FindRow("C");
  const Table1Row* h_row = report.FindRow("sigma_h");
  const Table1Row* hv_row = report.FindRow("sigma_h_centres");

  out << fmt::format("input:     {}, {} {} ({} samples)\n", context.source, context.volume_shape,
                     context.type, context.volume_samples);
  if (context.padding.empty()) {
    out << fmt::format("grid:      N = {}, {} samples ((2^N + 1)^{})\n", report.N,
                       report.samples, d);
  } else {
    out << fmt::format("grid:      N = {}, padded to {} ({} samples), padding {}\n", report.N,
                       report.grid_shape, report.samples, context.padding);
  }
  out << fmt::format("range:     [{:.6g}, {:.6g}] (span {:.6g})\n", report.range.min,
                     report.range.max, report.range.span());
  if (report.search) {
    const EpsilonSearch& s = *report.search;
    out << fmt::format(
        "search:    target |C| = {}: epsilon = {:.6g} gives |C| = {} ({:+.2f}%) after "
        "{} evaluations\n",
        report.target_cubes, report.epsilon, s.cubes,
        100.0 * (double(s.cubes) - double(report.target_cubes)) / double(report.target_cubes),
        s.evaluations);
    if (!s.within) out << fmt::format("           {}\n", s.note);
  }
  out << fmt::format("epsilon:   {:.6g} absolute = {:.6g} of the range\n", report.epsilon,
                     report.epsilon_fraction);
  out << fmt::format("|C|:       {} cubes before edge balancing, {} after\n\n",
                     report.cubes_before_balance, c_row ? c_row->primitives : 0);
  out << fmt::format("{:<9} {:>10} {:>11} {:>11} {:>9} {:>10} {:>11} {:>11}\n", "mesh",
                     "vertices", "primitives", simplex_name, "refined", "build ms", "bytes",
                     "explicit");
  for (const Table1Row& r : report.rows) {
    out << fmt::format("{:<9} {:>10} {:>11} {:>11} {:>9} {:>10.1f} {:>11} {:>11}\n", r.label,
                       r.vertices, Cell(r.primitives), Cell(r.simplices), Cell(r.refined),
                       1000 * r.build_seconds, r.bytes,
                       r.key == "C" ? absl::StrCat(r.text_bytes, " txt") : Cell(r.explicit_bytes));
  }
  out << fmt::format(
      "\n  C: primitives = cubes; bytes = 9 per cube (Morton code + level), \"txt\" = the "
      ".cubes file.\n"
      "  Sigma_h:  Algorithm 2 as written (an unrefined cube keeps its {}! Kuhn simplices).\n"
      "  Sigma_h': VARIANT, every cube's own 0-diamond refined too (refine_every_cube_centre;\n"
      "            matches Table 1's counts, contradicts the paper's Figure 7a).\n",
      d);
  if (report.FindRow("sigma_p")) {
    out << "  Sigma_p:  Plantinga-Vegter (a centre per cube, Delaunay faces); bytes = "
           "explicit.\n";
  } else {
    out << "  Sigma_p:  absent (3D only).\n";
  }
  out << fmt::format(
      "  Sigma_d:  diamond mesh of the hierarchy refined with closure while error > "
      "epsilon.\n"
      "  primitives (Sigma_h, Sigma_d) = diamonds owning a simplex (= .diamonds records); "
      "bytes = .diamonds file;\n"
      "  explicit = indexed mesh, 4 B per index and per coordinate. refined: Sigma_d = "
      "hierarchy.num_refined();\n"
      "  Sigma_h = distinct diamonds refined inside some cube ({} of them new vertices, "
      "Sigma_h': {}).\n\n",
      h_row ? h_row->new_vertices : 0, hv_row ? hv_row->new_vertices : 0);
  out << "times:    ";
  for (size_t i = 0; i < stages.size(); ++i) {
    out << (i == 0 ? " " : i % 5 == 0 ? ",\n           " : ", ");
    out << fmt::format("{} {:.1f} ms", stages[i].name, 1000 * stages[i].seconds);
  }
  out << fmt::format(
      "\nrate:      {:.3g} samples/s in error+C, {:.3g} samples/s over the pipeline "
      "({:.1f} ms, search excluded)\n",
      error_rate, Rate(double(report.samples), pipeline), 1000 * pipeline);
  if (report.iso) {
    out << fmt::format("\nisosurface at {}:\n", *report.iso);
    const char* cell_name = d == 2 ? "segments " : "triangles";
    for (const Table1Surface& s : report.surfaces) {
      if (s.mesh == "C") {
        out << fmt::format("  {:<9} {:>8} {}  cracks: {} open interior {} "
                           "(cell-by-cell on the octree)\n",
                           s.mesh, s.triangles, cell_name, s.open_interior,
                           d == 2 ? "endpoints" : "edges");
      } else {
        out << fmt::format("  {:<9} {:>8} {}  watertight {}{}\n", s.mesh, s.triangles,
                           cell_name, s.watertight ? "PASS" : "FAIL",
                           s.watertight ? "" : ": " + s.message);
      }
    }
  }
  out << "\nchecks:\n";
  for (const Table1Check& c : report.checks) {
    out << fmt::format("  {:<9} {:<40} {}{}\n", c.mesh, c.what, c.status.ok() ? "PASS" : "FAIL",
                       c.status.ok() ? "" : absl::StrCat(": ", c.status.message()));
  }
  if (!context.outputs.empty()) {
    out << "\nwrote:";
    for (const std::string& path : context.outputs) out << " " << path;
    out << "\n";
  }
  out << (report.pass() ? "PASS" : "FAIL") << "\n";
}

}  // namespace diamesh
