// The stages of the Table 1 experiment (table1.h) on one field and one
// threshold epsilon, one call each, so that RunTable1 and the pipeline
// benchmark run the same code: RunTable1 runs every stage once, in order;
// the benchmark times them one at a time, many times over.
//
// A stage replaces its output and reuses what it can of the previous run's
// memory (the balancer's and the triangulator's scratch, the meshes'
// capacity), as a pipeline over many volumes would. It reads the outputs of
// the stages listed after "from" below, which must have run (and not been
// released) before it.
#ifndef DIAMESH_EXPERIMENT_TABLE1_PIPELINE_H_
#define DIAMESH_EXPERIMENT_TABLE1_PIPELINE_H_

#include <optional>

#include "absl/status/status.h"
#include "core/bisection/triangulate.h"
#include "core/cubes/balance.h"
#include "core/encoding/diamond_encoding.h"
#include "core/field/scalar_field.h"
#include "core/grid/cube_mesh.h"
#include "core/grid/simplex_mesh.h"
#include "core/hierarchy/diamond_hierarchy.h"

namespace diamesh {

enum class Table1Stage {
  kRefineCubes,    // C before balancing: RefineCubesByError(field, N, epsilon)
  kBalance,        // C: the edge balance of kRefineCubes's mesh
  kSigmaH,         // from kBalance: Triangulate(C), Algorithm 2 as written
  kSigmaHCentres,  // from kBalance: Triangulate(C) with refine_every_cube_centre
  kSigmaP,         // from kBalance: TriangulatePlantingaVegter(C); 3D only
  kSigmaDRefine,   // Sigma_d's hierarchy: RefineDiamondsByError(field, N, epsilon)
  kSigmaDExtract,  // from kSigmaDRefine: its records (Encode) and DecodeToMesh
};
inline constexpr int kNumTable1Stages = 7;

// The name of the stage's time in the report: "error+C" (the cube errors
// are evaluated there), "balance", "Sigma_h", "Sigma_h'", "Sigma_p",
// "Sigma_d refine", "Sigma_d extract".
const char* Table1StageName(Table1Stage stage);

struct Table1PipelineOptions {
  // Give the simplicial meshes their cell data: SimplexMesh::level and
  // ::diamond_class (Sigma_d's levels by FillDiamondLevels). The encodings,
  // CountDiamonds and the VTU files need it; the benchmark times the
  // triangulations without it.
  bool cell_data = true;
};

// What the stages made, each valid once its stage has run.
struct Table1Outputs {
  CubeMesh refined_cubes;       // kRefineCubes
  CubeMesh cubes;               // kBalance: C
  SimplexMesh sigma_h;          // kSigmaH
  SimplexMesh sigma_h_centres;  // kSigmaHCentres: Sigma_h'
  SimplexMesh sigma_p;          // kSigmaP
  std::optional<DiamondHierarchy> hierarchy;  // kSigmaDRefine
  DiamondRecords sigma_d_records;             // kSigmaDExtract
  SimplexMesh sigma_d;                        // kSigmaDExtract
};

// Not thread-safe; not copyable (it holds scratch memory).
class Table1Pipeline {
 public:
  // [in] field: the (2^N + 1)^d vertex grid of level N (CheckVertexGrid);
  // it must outlive the pipeline. [in] epsilon: the threshold in absolute
  // units. The stages report a field that is not such a grid.
  Table1Pipeline(const ScalarField& field, int N, double epsilon,
                 Table1PipelineOptions options = {});
  Table1Pipeline(const Table1Pipeline&) = delete;
  Table1Pipeline& operator=(const Table1Pipeline&) = delete;

  // Runs one stage, replacing its output. Errors: FAILED_PRECONDITION when
  // a stage it reads from has not run; otherwise those of the core function
  // it calls (INVALID_ARGUMENT for a field that is not the grid, kSigmaP
  // outside 3D, RESOURCE_EXHAUSTED for meshes too large to index).
  absl::Status Run(Table1Stage stage);
  // Frees the stage's output (the benchmark does it, untimed, before a
  // timed run); the stages that read it cannot run until it runs again.
  void Release(Table1Stage stage);
  bool has_run(Table1Stage stage) const { return ran_[static_cast<int>(stage)]; }

  const ScalarField& field() const { return field_; }
  int N() const { return N_; }
  double epsilon() const { return epsilon_; }
  const Table1Outputs& outputs() const { return out_; }
  // Moves every output out (for a caller that keeps the meshes); no stage
  // has run afterwards.
  Table1Outputs TakeOutputs();

 private:
  const ScalarField& field_;
  const int N_;
  const double epsilon_;
  const Table1PipelineOptions options_;
  Table1Outputs out_;
  bool ran_[kNumTable1Stages] = {};
  Balancer balancer_;
  Triangulator triangulator_;  // shared by Sigma_h and Sigma_h'
};

}  // namespace diamesh

#endif  // DIAMESH_EXPERIMENT_TABLE1_PIPELINE_H_
