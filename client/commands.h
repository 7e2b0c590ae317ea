// The diamesh CLI's subcommands. Each Add*Command registers one CLI11
// subcommand on the app and returns how to run it once parsed.
#ifndef DIAMESH_CLIENT_COMMANDS_H_
#define DIAMESH_CLIENT_COMMANDS_H_

#include <functional>

#include "CLI/CLI.hpp"
#include "absl/status/status.h"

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

// Prints "diamesh: MESSAGE" on stderr (one line) and returns kExitBadInput.
int ReportError(const absl::Status& status);

}  // namespace diamesh::cli

#endif  // DIAMESH_CLIENT_COMMANDS_H_
