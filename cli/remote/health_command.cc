// diamesh health [--service S] [--wait SECONDS] [server flags]
//
// Prints the serving status (grpc.health.v1) and exits 0 iff SERVING; 1 for
// NOT_SERVING, or SERVICE_UNKNOWN when the server has no service S (the
// health service answers NOT_FOUND); 3 when the check itself fails (e.g.
// UNAVAILABLE). With --wait it polls until SERVING or until the seconds
// have passed, and then answers as the last check did.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <thread>

#include "absl/strings/str_cat.h"
#include "cli/remote/server_commands.h"
#include "fmt/core.h"

namespace diamesh::cli {
namespace {

struct HealthFlags {
  ServerFlags server;
  std::string service;
  double wait = 0;
};

int RunHealth(const HealthFlags& o) {
  using Clock = std::chrono::steady_clock;
  if (!std::isfinite(o.wait) || o.wait < 0 || o.wait > 1e6) {
    return ReportLocalError(absl::InvalidArgumentError(
        absl::StrCat("--wait ", o.wait, " is not a number of seconds in [0, 1e6]")));
  }
  absl::StatusOr<client::MeshClient> c = ConnectWithFlags(o.server, /*fast_reconnect=*/o.wait > 0);
  if (!c.ok()) return ReportLocalError(c.status());
  const Clock::time_point until =
      Clock::now() + std::chrono::milliseconds(static_cast<int64_t>(o.wait * 1000));
  while (true) {
    // Each attempt ends by the wait's end (a call that would hang on a
    // listener that is not gRPC included).
    client::MeshClient attempt = *c;
    if (o.wait > 0) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - Clock::now());
      attempt = c->WithDeadline(std::clamp(left, std::chrono::milliseconds(100),
                                           std::chrono::milliseconds(2000)));
    }
    auto status = attempt.Health(o.service);
    const bool serving = status.ok() && *status == grpc::health::v1::HealthCheckResponse::SERVING;
    // An unknown service is a final answer: no need to wait for it.
    const bool unknown = !status.ok() && status.status().code() == absl::StatusCode::kNotFound;
    if (serving || unknown || Clock::now() >= until) {
      if (status.ok()) {
        fmt::print("{}\n", client::ServingStatusName(*status));
        return serving ? kExitOk : kExitCheckFailed;
      }
      if (status.status().code() == absl::StatusCode::kNotFound) {
        fmt::print("SERVICE_UNKNOWN\n");
        fmt::print(stderr,
                   "diamesh: diameshd at {} has no service '{}'; its health service knows '' "
                   "(the server) and diamesh.v1.MeshService\n",
                   o.server.server, o.service);
        return kExitCheckFailed;
      }
      if (o.wait > 0) {
        fmt::print(stderr, "diamesh: not healthy within {} s\n", o.wait);
      }
      return ReportRpcError(status.status());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
}

}  // namespace

Command AddHealthCommand(CLI::App& app) {
  auto o = std::make_shared<HealthFlags>();
  CLI::App* sub = app.add_subcommand(
      "health",
      "Check the server's health: exit 0 iff SERVING (1 otherwise, 3 if unreachable)");
  sub->add_option("--service", o->service,
                  "the service to check (default: the server); one it does not have prints "
                  "SERVICE_UNKNOWN and exits 1");
  sub->add_option("--wait", o->wait,
                  "poll until SERVING, for at most this many seconds (default 0: check once)");
  AddServerFlags(sub, o->server);
  return {sub, [o] { return RunHealth(*o); }};
}

}  // namespace diamesh::cli
