// diamesh stats --name N [--json] [--compact] [server flags]
//
// The mesh's counts and, per storage form, the bytes on disk (SST files
// plus memtables) and the bytes per simplex; for a BOTH mesh also the ratio
// explicit bytes / diamond bytes.
#include <memory>
#include <optional>
#include <string>

#include "cli/remote/server_commands.h"
#include "fmt/core.h"
#include "nlohmann/json.hpp"

namespace diamesh::cli {
namespace {

struct StatsFlags {
  ServerFlags server;
  std::string name;
  bool json = false;
  bool compact = false;
};

int RunStats(const StatsFlags& o) {
  absl::StatusOr<client::MeshClient> c = ConnectWithFlags(o.server);
  if (!c.ok()) return ReportLocalError(c.status());
  client::v1::StatsRequest request;
  request.set_name(o.name);
  request.set_compact(o.compact);
  absl::StatusOr<client::v1::StatsResponse> s = c->Stats(request);
  if (!s.ok()) return ReportRpcError(s.status());
  const client::v1::Mesh& m = s->mesh();
  const client::v1::MeshCounts& n = m.counts();
  std::optional<uint64_t> diamond_bytes, explicit_bytes;
  for (const client::v1::StorageBytes& b : s->storage()) {
    if (b.form() == client::v1::STORAGE_FORM_DIAMOND) diamond_bytes = b.total_bytes();
    if (b.form() == client::v1::STORAGE_FORM_EXPLICIT) explicit_bytes = b.total_bytes();
  }
  std::optional<double> ratio;
  if (diamond_bytes && explicit_bytes && *diamond_bytes > 0) {
    ratio = static_cast<double>(*explicit_bytes) / static_cast<double>(*diamond_bytes);
  }
  if (o.json) {
    nlohmann::ordered_json j;
    j["name"] = m.name();
    j["kind"] = MeshKindName(m.kind());
    j["dim"] = m.dim();
    j["max_level"] = m.max_level();
    j["grid"] = m.grid();
    j["storage"] = StorageFormName(m.storage());
    j["version"] = m.version();
    j["counts"] = {{"cubes", n.cubes()},
                   {"diamonds", n.diamonds()},
                   {"refined_diamonds", n.refined_diamonds()},
                   {"simplices", n.simplices()},
                   {"vertices", n.vertices()}};
    j["storage_bytes"] = nlohmann::ordered_json::array();
    for (const client::v1::StorageBytes& b : s->storage()) {
      j["storage_bytes"].push_back({{"form", StorageFormName(b.form())},
                                    {"sst_bytes", b.sst_bytes()},
                                    {"memtable_bytes", b.memtable_bytes()},
                                    {"total_bytes", b.total_bytes()},
                                    {"bytes_per_simplex", b.bytes_per_simplex()}});
    }
    if (ratio) j["explicit_over_diamond"] = *ratio;
    fmt::print("{}\n", j.dump(2));
    return kExitOk;
  }
  fmt::print("{}\n", DescribeMesh(m));
  for (const client::v1::StorageBytes& b : s->storage()) {
    fmt::print("  {:<8} {:>14} bytes ({} in SST files, {} in memtables), {:.3f} bytes/simplex\n",
               StorageFormName(b.form()), b.total_bytes(), b.sst_bytes(), b.memtable_bytes(),
               b.bytes_per_simplex());
  }
  if (ratio) {
    fmt::print("  explicit / diamond = {:.2f}x (diamond storage is {:.1f}% of explicit)\n",
               *ratio, 100.0 / *ratio);
  }
  return kExitOk;
}

}  // namespace

Command AddStatsCommand(CLI::App& app) {
  auto o = std::make_shared<StatsFlags>();
  CLI::App* sub = app.add_subcommand(
      "stats", "A mesh's counts and bytes on disk per storage form (diamond vs explicit)");
  sub->add_option("--name", o->name, "the mesh")->required();
  sub->add_flag("--json", o->json, "print one JSON object");
  sub->add_flag("--compact", o->compact,
                "first flush the memtables and compact the mesh's key ranges, so that every "
                "storage form is measured as compressed SST files");
  AddServerFlags(sub, o->server);
  return {sub, [o] { return RunStats(*o); }};
}

}  // namespace diamesh::cli
