// Limits on what a CLI command may build, from this machine's memory or a
// --max-cells flag, and the one-line refusal when an estimate is over them
// (core/cubes/size_estimate.h makes the estimates).
#ifndef DIAMESH_CLI_RESOURCE_LIMITS_H_
#define DIAMESH_CLI_RESOURCE_LIMITS_H_

#include <cstdint>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "core/cubes/size_estimate.h"

namespace diamesh::cli {

// The default memory budget: half of MachineMemoryBytes (4 GiB when that is
// unknown), leaving room for the page cache and other processes.
uint64_t DefaultMemoryBudget();

// Peak resident bytes per output cell, measured on this project's commands
// (at sizes of 10^6 to 10^7 cells; the figures round up):
//   generate: the cube vector as it grows (28-byte cubes, doubling);
//   balance: input, output and the split-node sets;
//   triangulate and decode: the indexed simplices with their cell data,
//   vertices and the scratch of the triangulation.
inline constexpr uint64_t kGenerateBytesPerCube = 64;
inline constexpr uint64_t kBalanceBytesPerCube = 96;
uint64_t SimplexBytes(int d);

// A limit on the cells (cubes or simplices) one command builds.
struct CellLimit {
  uint64_t cells = 0;
  std::string why;  // how it was set, for messages
};

// [in] max_cells: the --max-cells flag, 0 for the default: what fits in
// DefaultMemoryBudget at bytes_per_cell (> 0) each.
CellLimit ResolveCellLimit(uint64_t max_cells, uint64_t bytes_per_cell);

// OK when the estimate is within the limit; otherwise RESOURCE_EXHAUSTED,
// one line: "WHAT would make [up to | at least] N UNIT, over the limit of L
// UNIT (WHY)".
absl::Status CheckCellLimit(std::string_view what, const CountEstimate& estimate,
                            std::string_view unit, const CellLimit& limit);

// The help text of --max-cells: the default limit on this machine for
// bytes_per_cell, and what it means (`meaning`, e.g. the largest uniform
// level per dimension).
std::string MaxCellsHelp(std::string_view unit, uint64_t bytes_per_cell,
                         std::string_view meaning);

// "23.4 GiB".
std::string FormatBytes(uint64_t bytes);

}  // namespace diamesh::cli

#endif  // DIAMESH_CLI_RESOURCE_LIMITS_H_
