#include "experiment/table1_pipeline.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "core/adapt/error_refinement.h"
#include "core/baseline/plantinga_vegter.h"
#include "core/bisection/diamond_levels.h"

namespace diamesh {
namespace {

// The stage whose output a stage reads, or the stage itself for none.
Table1Stage InputOf(Table1Stage stage) {
  switch (stage) {
    case Table1Stage::kBalance:
      return Table1Stage::kRefineCubes;
    case Table1Stage::kSigmaH:
    case Table1Stage::kSigmaHCentres:
    case Table1Stage::kSigmaP:
      return Table1Stage::kBalance;
    case Table1Stage::kSigmaDExtract:
      return Table1Stage::kSigmaDRefine;
    default:
      return stage;
  }
}

}  // namespace

const char* Table1StageName(Table1Stage stage) {
  switch (stage) {
    case Table1Stage::kRefineCubes: return "error+C";
    case Table1Stage::kBalance: return "balance";
    case Table1Stage::kSigmaH: return "Sigma_h";
    case Table1Stage::kSigmaHCentres: return "Sigma_h'";
    case Table1Stage::kSigmaP: return "Sigma_p";
    case Table1Stage::kSigmaDRefine: return "Sigma_d refine";
    case Table1Stage::kSigmaDExtract: return "Sigma_d extract";
  }
  return "?";
}

Table1Pipeline::Table1Pipeline(const ScalarField& field, int N, double epsilon,
                               Table1PipelineOptions options)
    : field_(field), N_(N), epsilon_(epsilon), options_(options) {}

absl::Status Table1Pipeline::Run(Table1Stage stage) {
  const Table1Stage input = InputOf(stage);
  if (input != stage && !has_run(input)) {
    return absl::FailedPreconditionError(absl::StrCat(
        "table1 stage ", Table1StageName(stage), " reads the output of stage ",
        Table1StageName(input), ", which has not run"));
  }
  ran_[static_cast<int>(stage)] = false;
  TriangulateOptions triangulate;
  triangulate.cell_data = options_.cell_data;
  triangulate.validate = false;  // C is edge-balanced by construction (RunTable1 checks it)
  switch (stage) {
    case Table1Stage::kRefineCubes: {
      absl::StatusOr<CubeMesh> c = RefineCubesByError(field_, N_, epsilon_);
      if (!c.ok()) return c.status();
      out_.refined_cubes = std::move(*c);
      break;
    }
    case Table1Stage::kBalance:
      balancer_.Run(out_.refined_cubes, Connectivity::kEdge, out_.cubes);
      break;
    case Table1Stage::kSigmaH:
      if (absl::Status st = triangulator_.Run(out_.cubes, triangulate, out_.sigma_h); !st.ok()) {
        return st;
      }
      break;
    case Table1Stage::kSigmaHCentres:
      triangulate.refine_every_cube_centre = true;
      if (absl::Status st = triangulator_.Run(out_.cubes, triangulate, out_.sigma_h_centres);
          !st.ok()) {
        return st;
      }
      break;
    case Table1Stage::kSigmaP: {
      absl::StatusOr<SimplexMesh> p = TriangulatePlantingaVegter(out_.cubes);
      if (!p.ok()) return p.status();
      out_.sigma_p = std::move(*p);
      break;
    }
    case Table1Stage::kSigmaDRefine: {
      out_.hierarchy.reset();
      absl::StatusOr<DiamondHierarchy> h = RefineDiamondsByError(field_, N_, epsilon_);
      if (!h.ok()) return h.status();
      out_.hierarchy.emplace(std::move(*h));
      break;
    }
    case Table1Stage::kSigmaDExtract:
      out_.sigma_d_records = out_.hierarchy->Encode();
      out_.sigma_d = DecodeToMesh(out_.sigma_d_records);
      if (options_.cell_data && out_.sigma_d.level.empty()) FillDiamondLevels(out_.sigma_d);
      break;
  }
  ran_[static_cast<int>(stage)] = true;
  return absl::OkStatus();
}

void Table1Pipeline::Release(Table1Stage stage) {
  ran_[static_cast<int>(stage)] = false;
  switch (stage) {
    case Table1Stage::kRefineCubes: out_.refined_cubes = {}; break;
    case Table1Stage::kBalance: out_.cubes = {}; break;
    case Table1Stage::kSigmaH: out_.sigma_h = {}; break;
    case Table1Stage::kSigmaHCentres: out_.sigma_h_centres = {}; break;
    case Table1Stage::kSigmaP: out_.sigma_p = {}; break;
    case Table1Stage::kSigmaDRefine: out_.hierarchy.reset(); break;
    case Table1Stage::kSigmaDExtract:
      out_.sigma_d_records = {};
      out_.sigma_d = {};
      break;
  }
}

Table1Outputs Table1Pipeline::TakeOutputs() {
  for (bool& r : ran_) r = false;
  return std::exchange(out_, Table1Outputs{});
}

}  // namespace diamesh
