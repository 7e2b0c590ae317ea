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
// time and the bytes of each mesh's encoding; every check on every mesh;
// and, with an iso value, every mesh's isosurface. Pure computation: the
// caller reads the field and writes whatever files it wants from the
// report (table1_report.h prints it).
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
//               is finer is centred at a corner of C too. Both are given
//               (CountRefinedInCubes, core/bisection/refined_diamonds.h); the
//               second ("new vertices") equals V(Sigma_h) - V(C).
//   bytes:      C: 9 per cube in memory (8-byte Morton code + level byte), and
//               the .cubes text; Sigma_h, Sigma_d: the serialized .diamonds
//               file (SerializeDiamonds); Sigma_p, and all simplicial meshes for
//               comparison: an explicit indexed mesh, 4 bytes per index and
//               4 per coordinate.
// Values at mesh vertices (kept meshes, isosurfaces): the field's sample at
// a grid point; at the half-way points of the finer grid (centres of level-N
// cubes in Sigma_h' and Sigma_p) the multilinear interpolation of the field,
// i.e. the average of the 2^k samples around it.
//
// Cell data "level" (kept meshes): for Sigma_h, Sigma_h' and Sigma_p the
// level of the cube of C that holds the simplex (Triangulate's convention);
// for Sigma_d, which has no C, the level of the simplex's diamond's cube of
// side 2^(scale+1) (Diamond::cube_level, FillDiamondLevels; on a Sigma_h
// that is one level finer for the simplices of refined edges,
// diamond_levels.h). Sigma_d's hierarchy is over grid N+1 with the samples
// on its even points (error_refinement.h), like Sigma_h's vertex grid: its
// finest simplices are the Kuhn simplices of level-N cells, and every
// vertex is a sample.
#ifndef DIAMESH_EXPERIMENT_TABLE1_H_
#define DIAMESH_EXPERIMENT_TABLE1_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/adapt/epsilon_search.h"
#include "core/field/scalar_field.h"
#include "core/grid/cube_mesh.h"
#include "core/grid/simplex_mesh.h"
#include "core/surface/isosurface.h"

namespace diamesh {

struct Table1Options {
  // The threshold: exactly one of the three.
  std::optional<double> epsilon;           // absolute units, finite, >= 0
  std::optional<double> relative_epsilon;  // a fraction (>= 0) of the value range
  std::optional<int64_t> target_cubes;     // searched: |C| within 1% of this (>= 1)
  // With target_cubes, the most |C| evaluations of the search (>= 3).
  int search_iterations = 40;
  // The isosurface of every mesh at this value (finite; fields of dim 2 or 3).
  std::optional<double> iso;
  // Keep the meshes, their vertex values and the isosurfaces in the report
  // (Table1Report::meshes), for a caller that writes them.
  bool keep_meshes = false;
};

// One row of the table. -1 (printed "-") where a column does not apply.
struct Table1Row {
  std::string key;    // "C", "sigma_h", "sigma_h_centres", "sigma_p", "sigma_d"
  std::string label;  // "C", "Sigma_h", "Sigma_h'", "Sigma_p", "Sigma_d"
  int64_t vertices = 0;
  int64_t primitives = -1;
  int64_t simplices = -1;
  int64_t refined = -1;
  int64_t new_vertices = -1;  // Sigma_h, Sigma_h': refined-diamond centres not corners of C
  double build_seconds = 0;   // the mesh's stages (C: refinement and balance)
  int64_t bytes = 0;          // -1 when the encoding failed (a failed check)
  std::string bytes_kind;
  int64_t explicit_bytes = -1;  // simplicial meshes: the explicit indexed mesh
  int64_t text_bytes = -1;      // C: the .cubes text
};

// One check on one mesh: conformity, orientation, volume, a closed-form
// count, the encoding, watertight isosurfaces.
struct Table1Check {
  std::string mesh;  // a row label: "C", "Sigma_h", ...
  std::string what;
  absl::Status status;
};

// Wall seconds of one stage.
struct Table1StageTime {
  std::string name;  // "epsilon search", Table1StageName(...), "isosurface"
  double seconds = 0;
};

struct Table1Surface {
  std::string mesh;  // a row label
  int64_t triangles = 0;  // cells: triangles in 3D, segments in 2D
  int64_t vertices = 0;
  // Simplicial meshes: CheckWatertight passed (also a check); C: no open
  // interior facet, which the octree cell by cell is not expected to give.
  bool watertight = true;
  std::string message;        // CheckWatertight's, when not watertight
  int64_t open_interior = 0;  // interior facets in one cell only (cracks)
};

// A kept simplicial mesh (Table1Options::keep_meshes).
struct Table1Mesh {
  std::string key;    // as Table1Row::key
  std::string label;  // as Table1Row::label
  SimplexMesh mesh;   // with cell data (level, diamond_class)
  std::vector<float> values;  // the field at each vertex (see the file comment)
  TriangleMesh surface;       // with Table1Options::iso
};

struct Table1Meshes {
  CubeMesh cubes;              // C
  TriangleMesh cubes_surface;  // with iso: marching simplices on C cell by cell
  std::vector<Table1Mesh> simplicial;  // in row order
};

struct Table1Report {
  int dim = 0;
  int N = 0;                // the vertex grid's level
  std::string grid_shape;   // "33x33x33"
  int64_t samples = 0;      // (2^N + 1)^d
  ValueRange range;
  double epsilon = 0;           // absolute
  double epsilon_fraction = 0;  // of the range (ErrorFraction)
  int64_t target_cubes = 0;              // with Table1Options::target_cubes
  std::optional<EpsilonSearch> search;   // with Table1Options::target_cubes
  int64_t cubes_before_balance = 0;
  std::vector<Table1Row> rows;  // C, Sigma_h, Sigma_h', Sigma_p (3D), Sigma_d
  std::vector<Table1Check> checks;
  // In order: "epsilon search" (when searched), the stages of
  // table1_pipeline.h, "isosurface" (with iso; extraction only).
  std::vector<Table1StageTime> stages;
  std::optional<double> iso;
  std::vector<Table1Surface> surfaces;  // with iso: the simplicial meshes, then C
  std::optional<Table1Meshes> meshes;   // with Table1Options::keep_meshes

  // Every check passed.
  bool pass() const;
  // The row with this key, or null.
  const Table1Row* FindRow(std::string_view key) const;
};

// The level N >= 1 of a field on the (2^N + 1)^d vertex grid (grid_sampling.h).
// INVALID_ARGUMENT naming the field's shape otherwise.
absl::StatusOr<int> Table1GridLevel(const ScalarField& field);

// OK when RunTable1 takes the options for a field of dimension dim;
// INVALID_ARGUMENT naming the option otherwise.
absl::Status ValidateTable1Options(const Table1Options& options, int dim);

// The experiment (file comment). A failed check is in the report (pass()),
// not an error. Errors: Table1GridLevel's and ValidateTable1Options's;
// those of the stages (table1_pipeline.h) and of the isosurfaces.
absl::StatusOr<Table1Report> RunTable1(const ScalarField& field, const Table1Options& options);

}  // namespace diamesh

#endif  // DIAMESH_EXPERIMENT_TABLE1_H_
