#include "cli/resource_limits.h"

#include <algorithm>
#include <cstdio>
#include <string>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/strip.h"
#include "core/util/machine_memory.h"

namespace diamesh::cli {
namespace {

// The digits, and for large counts their magnitude: "144115188075855872
// (1.44e+17)".
std::string Count(uint64_t v) {
  if (v == UINT64_MAX) return "more than 1.8e+19";
  if (v < 100'000) return absl::StrCat(v);
  return absl::StrFormat("%d (%.3g)", v, static_cast<double>(v));
}

}  // namespace

uint64_t DefaultMemoryBudget() {
  const uint64_t m = MachineMemoryBytes();
  return m > 0 ? m / 2 : uint64_t{4} << 30;
}

uint64_t SimplexBytes(int d) {
  // Per simplex: d + 1 vertex ids (4 bytes each), level and class (1 each),
  // about 1/d! vertices of 4 d bytes, and the triangulation's scratch,
  // which the measurements put at as much again.
  return 2 * (4 * (d + 1) + 2) + 16;
}

std::string FormatBytes(uint64_t bytes) {
  return absl::StrFormat("%.1f GiB", static_cast<double>(bytes) / (uint64_t{1} << 30));
}

CellLimit ResolveCellLimit(uint64_t max_cells, uint64_t bytes_per_cell) {
  if (max_cells > 0) return {max_cells, "--max-cells"};
  const uint64_t budget = DefaultMemoryBudget();
  return {std::max<uint64_t>(1, budget / bytes_per_cell),
          absl::StrCat("what fits in half of this machine's memory, ", FormatBytes(budget),
                       ", at ", bytes_per_cell, " bytes each; set --max-cells to change it")};
}

absl::Status CheckCellLimit(std::string_view what, const CountEstimate& estimate,
                            std::string_view unit, const CellLimit& limit) {
  if (estimate.count <= limit.cells) return absl::OkStatus();
  const char* how = estimate.kind == CountEstimate::kExact    ? ""
                    : estimate.kind == CountEstimate::kAtMost ? "up to "
                                                              : "at least ";
  const char* note = estimate.kind == CountEstimate::kAtMost ? " (an upper bound)" : "";
  return absl::ResourceExhaustedError(
      absl::StrCat(std::string(what), " would make ", how, Count(estimate.count), " ",
                   std::string(unit), note, ", over the limit of ", Count(limit.cells), " ",
                   std::string(unit), " (", limit.why, ")"));
}

std::string MaxCellsHelp(std::string_view unit, uint64_t bytes_per_cell,
                         std::string_view meaning) {
  const CellLimit def = ResolveCellLimit(0, bytes_per_cell);
  const std::string u(unit), m(meaning);
  return absl::StrCat("refuse at once (exit 2) when the ", u,
                      " to build would be more than this; default 0: what fits in half of "
                      "this machine's memory (",
                      FormatBytes(DefaultMemoryBudget()), " at ", bytes_per_cell, " bytes per ",
                      u.substr(0, u.size() - 1), ": ", Count(def.cells), " ", u,
                      m.empty() ? "" : "; ", m, ")");
}

}  // namespace diamesh::cli
