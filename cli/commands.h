// The diamesh CLI's subcommands. Each Add*Command registers one CLI11
// subcommand on the app and returns how to run it once parsed.
#ifndef DIAMESH_CLI_COMMANDS_H_
#define DIAMESH_CLI_COMMANDS_H_

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "CLI/CLI.hpp"
#include "cli/file_io.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/grid/cube_mesh.h"

namespace diamesh::cli {

// Exit statuses.
inline constexpr int kExitOk = 0;
inline constexpr int kExitCheckFailed = 1;  // check: some check failed
inline constexpr int kExitBadInput = 2;     // bad input, bad flags, I/O error

struct Command {
  CLI::App* app;             // the subcommand, owned by the parent app
  std::function<int()> run;  // runs it with the parsed options; exit status
};

Command AddGenerateCommand(CLI::App& app);
Command AddBalanceCommand(CLI::App& app);
Command AddTriangulateCommand(CLI::App& app);
Command AddCheckCommand(CLI::App& app);
Command AddEncodeCommand(CLI::App& app);
Command AddDecodeCommand(CLI::App& app);
Command AddHierarchyCommand(CLI::App& app);
Command AddTable1Command(CLI::App& app);  // table1_command.cc

// The edge-balanced mesh to triangulate: Balance(in) or, with no_balance,
// in itself if it is edge-balanced. [in] lines: in's line numbers (as
// ReadCubesFile), used with no_balance to name the offending cubes' lines;
// [in] path names the input. Error: "PATH:LINE: the mesh is not
// edge-balanced, as --no-balance requires: ...". Balancing stops, with
// RESOURCE_EXHAUSTED, once its result is over the memory default at
// kBalanceBytesPerCube.
absl::StatusOr<CubeMesh> EdgeBalancedCubes(CubeMesh in, const std::vector<int64_t>& lines,
                                           const std::string& path, bool no_balance);

// Refusals of triangulate and encode before their work, against the limit
// on simplices (--max-cells, or the memory default at SimplexBytes(d)):
// InputFits before balancing (the input's d! simplices per cube are a lower
// bound); BalancedFits before triangulating (Theorem 5.1's bound, and when
// that is over, the exact closed form). RESOURCE_EXHAUSTED naming the
// estimate, the limit and `path`.
absl::Status CheckTriangulationInputFits(const CubeMesh& in, uint64_t max_cells,
                                         const std::string& path);
absl::Status CheckTriangulationFits(const CubeMesh& balanced, uint64_t max_cells,
                                    const std::string& path);

// decode, also run by triangulate on a .diamonds input.
struct DecodeFlags {
  std::string in;   // .diamonds
  std::string out;  // .simplices or .vtu, by its extension
  std::string vtu;  // optional .vtu (dim 2 or 3)
  bool ascii = false;  // .vtu as ASCII
  bool json = false;
  uint64_t max_cells = 0;  // 0: the memory default
  SliceFlags slices;
};
int RunDecode(const DecodeFlags& o);

// Prints "diamesh: MESSAGE" on stderr (one line) and returns kExitBadInput.
int ReportError(const absl::Status& status);

}  // namespace diamesh::cli

#endif  // DIAMESH_CLI_COMMANDS_H_
