// diamesh create --name N --dim D --max-level L --kind cubes|diamonds
//                [--storage diamond|explicit|both]
//                [--field sphere|torus|marschner-lobb|hydrogen|uploaded]
//                [server flags]
#include <memory>
#include <string>

#include "cli/remote/server_commands.h"
#include "fmt/core.h"

namespace diamesh::cli {
namespace {

struct CreateFlags {
  ServerFlags server;
  std::string name;
  int dim = 0;
  int max_level = 0;
  std::string kind;
  std::string storage = "diamond";
  std::string field;
};

int RunCreate(const CreateFlags& o) {
  absl::StatusOr<client::MeshClient> c = ConnectWithFlags(o.server);
  if (!c.ok()) return ReportLocalError(c.status());
  client::v1::CreateMeshRequest r;
  r.set_name(o.name);
  r.set_dim(o.dim);
  r.set_max_level(o.max_level);
  r.set_kind(o.kind == "cubes" ? client::v1::MESH_KIND_CUBES : client::v1::MESH_KIND_DIAMONDS);
  r.set_storage(o.storage == "explicit" ? client::v1::STORAGE_FORM_EXPLICIT
                : o.storage == "both"   ? client::v1::STORAGE_FORM_BOTH
                                        : client::v1::STORAGE_FORM_DIAMOND);
  if (o.field == "uploaded") {
    r.mutable_field()->mutable_uploaded();
  } else if (!o.field.empty()) {
    r.mutable_field()->mutable_synthetic()->set_kind(o.field);
  }
  absl::StatusOr<client::v1::Mesh> mesh = c->CreateMesh(r);
  if (!mesh.ok()) return ReportRpcError(mesh.status());
  fmt::print("created {}\n", DescribeMesh(*mesh));
  return kExitOk;
}

}  // namespace

Command AddCreateCommand(CLI::App& app) {
  auto o = std::make_shared<CreateFlags>();
  CLI::App* sub = app.add_subcommand("create", "Create a mesh on the server");
  sub->add_option("--name", o->name, "the mesh name: 1 to 128 of [A-Za-z0-9_.-]")->required();
  sub->add_option("--dim", o->dim, "dimension D, 2..6")->required();
  sub->add_option("--max-level", o->max_level,
                  "cubes: the finest cube level (vertex grid L+1); diamonds: the grid level")
      ->required();
  sub->add_option("--kind", o->kind, "cubes or diamonds")
      ->required()
      ->check(CLI::IsMember({"cubes", "diamonds"}));
  sub->add_option("--storage", o->storage, "diamond, explicit or both")
      ->capture_default_str()
      ->check(CLI::IsMember({"diamond", "explicit", "both"}));
  sub->add_option("--field", o->field,
                  "a scalar field: sphere, torus, marschner-lobb, hydrogen, or uploaded "
                  "(samples come later with 'upload --volume')")
      ->check(CLI::IsMember({"sphere", "torus", "marschner-lobb", "hydrogen", "uploaded"}));
  AddServerFlags(sub, o->server);
  return {sub, [o] { return RunCreate(*o); }};
}

}  // namespace diamesh::cli
