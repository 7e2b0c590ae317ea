// diamesh list [server flags]: one line per mesh.
#include <memory>

#include "cli/remote/server_commands.h"
#include "fmt/core.h"

namespace diamesh::cli {
namespace {

int RunList(const ServerFlags& o) {
  absl::StatusOr<client::MeshClient> c = ConnectWithFlags(o);
  if (!c.ok()) return ReportLocalError(c.status());
  absl::StatusOr<std::vector<client::v1::Mesh>> meshes = c->ListMeshes();
  if (!meshes.ok()) return ReportRpcError(meshes.status());
  for (const client::v1::Mesh& m : *meshes) fmt::print("{}\n", DescribeMesh(m));
  fmt::print("{} mesh{}\n", meshes->size(), meshes->size() == 1 ? "" : "es");
  return kExitOk;
}

}  // namespace

Command AddListCommand(CLI::App& app) {
  auto o = std::make_shared<ServerFlags>();
  CLI::App* sub = app.add_subcommand("list", "List the server's meshes");
  AddServerFlags(sub, *o);
  return {sub, [o] { return RunList(*o); }};
}

}  // namespace diamesh::cli
