// Table1Report (table1.h) as `diamesh table1` prints it: a text table with
// notes, or one JSON object on one line. The keys and their order are part
// of the interface (docs/table1.md, scripts and tests read them):
//
//   source, type, dim, volume_shape, volume_samples, N, grid_shape, samples,
//   padding, range {min, max}, epsilon, epsilon_fraction,
//   [search {target_cubes, cubes, evaluations, within_1_percent, note}],
//   cubes_before_balance,
//   rows [{mesh, label, vertices, primitives, simplices, refined,
//          new_vertices, build_seconds, bytes, bytes_kind, explicit_bytes,
//          text_bytes}],
//   stages {NAME: seconds, ...}, pipeline_seconds, error_samples_per_second,
//   pipeline_samples_per_second,
//   checks [{mesh, check, pass, message}],
//   [isosurface {iso, surfaces [{mesh, triangles, vertices, watertight,
//                                open_interior_facets}]}],
//   outputs [PATH, ...], pass
//
// Columns that do not apply are null (in the text "-"). Seconds have 6
// decimals, epsilon 9 significant digits, rates are integers. The stages
// start with the caller's "read"; pipeline_seconds is their sum without the
// epsilon search.
#ifndef DIAMESH_EXPERIMENT_TABLE1_REPORT_H_
#define DIAMESH_EXPERIMENT_TABLE1_REPORT_H_

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "experiment/table1.h"
#include "nlohmann/json.hpp"

namespace diamesh {

// What the caller did around RunTable1: where the field came from, and the
// files it wrote.
struct Table1Context {
  std::string source;         // the volume's path, or "synthetic KIND (dim D)"
  std::string type;           // the samples as read: "uint8", "float32", "NRRD", ...
  std::string volume_shape;   // the volume as read: "64x64x64"
  int64_t volume_samples = 0;
  // How the volume was padded onto the grid: "clamp", "zero" or "min";
  // empty for a field made on the grid (a synthetic one), printed "none".
  std::string padding;
  double read_seconds = 0;           // the "read" stage
  std::vector<std::string> outputs;  // paths written
};

// The JSON object, keys in the order of the file comment.
nlohmann::ordered_json Table1Json(const Table1Report& report, const Table1Context& context);

// Table1Json on one line, with ", " and ": " between items (the layout that
// --json has always had and that line-oriented tools grep), then "\n".
void PrintTable1Json(const Table1Report& report, const Table1Context& context,
                     std::ostream& out);

// The text report: input, threshold, the table, notes on the columns, stage
// times, isosurfaces, every check with PASS or FAIL, the outputs, and a last
// line PASS or FAIL (report.pass()).
void PrintTable1Text(const Table1Report& report, const Table1Context& context,
                     std::ostream& out);

}  // namespace diamesh

#endif  // DIAMESH_EXPERIMENT_TABLE1_REPORT_H_
