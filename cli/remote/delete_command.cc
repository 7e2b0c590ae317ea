// diamesh delete --name N [server flags]
#include <memory>
#include <string>

#include "cli/remote/server_commands.h"
#include "fmt/core.h"

namespace diamesh::cli {
namespace {

struct DeleteFlags {
  ServerFlags server;
  std::string name;
};

int RunDelete(const DeleteFlags& o) {
  absl::StatusOr<client::MeshClient> c = ConnectWithFlags(o.server);
  if (!c.ok()) return ReportLocalError(c.status());
  if (absl::Status st = c->DeleteMesh(o.name); !st.ok()) return ReportRpcError(st);
  fmt::print("deleted {}\n", o.name);
  return kExitOk;
}

}  // namespace

Command AddDeleteCommand(CLI::App& app) {
  auto o = std::make_shared<DeleteFlags>();
  CLI::App* sub = app.add_subcommand("delete", "Delete a mesh from the server");
  sub->add_option("--name", o->name, "the mesh")->required();
  AddServerFlags(sub, o->server);
  return {sub, [o] { return RunDelete(*o); }};
}

}  // namespace diamesh::cli
