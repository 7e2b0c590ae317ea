// diamesh: bisection triangulations of nested hypercubic meshes.
//
// Exit status: 0 success, 1 a check failed (check), 2 bad input or flags,
// 3 an RPC error (server subcommands, server_commands.h).
#include <cstdio>
#include <exception>
#include <new>
#include <string>
#include <vector>

#include "CLI/CLI.hpp"
#include "cli/commands.h"
#include "cli/progress.h"
#include "cli/remote/server_commands.h"
#include "diamesh_version.h"
#include "fmt/core.h"

namespace diamesh::cli {

int ReportError(const absl::Status& status) {
  ClearProgressLine();
  std::string message(status.message());
  for (char& c : message) {
    if (c == '\n') c = ' ';
  }
  fmt::print(stderr, "diamesh: {}\n", message);
  return kExitBadInput;
}

namespace {

int Main(int argc, char** argv) {
  CLI::App app{"Bisection triangulations of nested hypercubic meshes "
               "(Weiss & De Floriani, IMR 2010).",
               "diamesh"};
  app.set_version_flag("--version",
                       std::string("diamesh ") + DIAMESH_VERSION + " (" + DIAMESH_GIT_DESCRIBE + ")");
  app.set_help_all_flag("--help-all", "Print this help with every subcommand's flags and exit");
  app.require_subcommand(1);
  const std::vector<Command> commands = {
      AddGenerateCommand(app), AddBalanceCommand(app), AddTriangulateCommand(app),
      AddCheckCommand(app),    AddEncodeCommand(app),  AddDecodeCommand(app),
      AddHierarchyCommand(app), AddTable1Command(app),
      // Server subcommands (server_commands.h).
      AddCreateCommand(app), AddUploadCommand(app), AddRefineCommand(app),
      AddExtractCommand(app), AddStatsCommand(app), AddListCommand(app),
      AddDeleteCommand(app), AddHealthCommand(app)};
  // diamesh help [COMMAND]: the same text as --help.
  std::string help_topic;
  CLI::App* help = app.add_subcommand("help", "Print this help, or a subcommand's: help [COMMAND]");
  help->add_option("command", help_topic, "the subcommand");
  // CLI11 would call an unknown subcommand a missing one: say what it is.
  if (argc > 1 && argv[1][0] != '-') {
    bool known = false;
    for (const Command& c : commands) known = known || c.app->check_name(argv[1]);
    known = known || help->check_name(argv[1]);
    if (!known) {
      fmt::print(stderr,
                 "diamesh: unknown subcommand '{}': expected generate, balance, "
                 "triangulate, check, encode, decode, hierarchy, table1, create, upload, "
                 "refine, extract, stats, list, delete, health or help (see 'diamesh "
                 "--help')\n",
                 argv[1]);
      return kExitBadInput;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForVersion& e) {
    fmt::print("{}\n", e.what());
    return 0;
  } catch (const CLI::ParseError& e) {
    // --help and friends exit 0 with their text on stdout.
    if (e.get_exit_code() == 0) return app.exit(e);
    fmt::print(stderr, "diamesh: {} (see 'diamesh --help')\n", e.what());
    return kExitBadInput;
  }
  if (help->parsed()) {
    if (help_topic.empty()) {
      // Not app.help(): with a subcommand parsed, it describes that one.
      fmt::print("{}", app.get_formatter()->make_help(&app, app.get_name(), CLI::AppFormatMode::Normal));
      return kExitOk;
    }
    for (const Command& c : commands) {
      if (c.app->check_name(help_topic)) {
        fmt::print("{}", c.app->help(app.get_name()));
        return kExitOk;
      }
    }
    fmt::print(stderr, "diamesh: help: unknown subcommand '{}' (see 'diamesh --help')\n",
               help_topic);
    return kExitBadInput;
  }
  for (const Command& c : commands) {
    if (c.app->parsed()) return c.run();
  }
  return kExitBadInput;  // unreachable: a subcommand is required
}

}  // namespace
}  // namespace diamesh::cli

int main(int argc, char** argv) {
  try {
    return diamesh::cli::Main(argc, argv);
  } catch (const std::bad_alloc&) {
    std::fputs("diamesh: out of memory\n", stderr);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "diamesh: internal error: %s\n", e.what());
  }
  return diamesh::cli::kExitBadInput;
}
