// diamesh health [--service S] [server flags]
//
// Prints the serving status (grpc.health.v1); exit 0 iff SERVING, 1 for
// another status, 3 when the check itself fails (e.g. UNAVAILABLE).
#include <memory>
#include <string>

#include "cli/remote/server_commands.h"
#include "fmt/core.h"

namespace diamesh::cli {
namespace {

struct HealthFlags {
  ServerFlags server;
  std::string service;
};

int RunHealth(const HealthFlags& o) {
  absl::StatusOr<client::MeshClient> c = ConnectWithFlags(o.server);
  if (!c.ok()) return ReportLocalError(c.status());
  auto status = c->Health(o.service);
  if (!status.ok()) return ReportRpcError(status.status());
  fmt::print("{}\n", client::ServingStatusName(*status));
  return *status == grpc::health::v1::HealthCheckResponse::SERVING ? kExitOk
                                                                    : kExitCheckFailed;
}

}  // namespace

Command AddHealthCommand(CLI::App& app) {
  auto o = std::make_shared<HealthFlags>();
  CLI::App* sub = app.add_subcommand(
      "health", "Check the server's health: exit 0 iff SERVING (1 otherwise, 3 if unreachable)");
  sub->add_option("--service", o->service, "the service to check (default: the server)");
  AddServerFlags(sub, o->server);
  return {sub, [o] { return RunHealth(*o); }};
}

}  // namespace diamesh::cli
