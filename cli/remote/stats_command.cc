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

namespace diamesh::cli {
namespace {

struct StatsFlags {
  ServerFlags server;
  std::string name;
  bool json = false;
  bool compact = false;
};

std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += fmt::format("\\u{:04x}", static_cast<int>(c));
    } else {
      out += c;
    }
  }
  return out + "\"";
}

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
    fmt::print("{{\"name\": {}, \"kind\": \"{}\", \"dim\": {}, \"max_level\": {}, \"grid\": {}, "
               "\"storage\": \"{}\", \"version\": {},\n",
               JsonString(m.name()), MeshKindName(m.kind()), m.dim(), m.max_level(), m.grid(),
               StorageFormName(m.storage()), m.version());
    fmt::print(" \"counts\": {{\"cubes\": {}, \"diamonds\": {}, \"refined_diamonds\": {}, "
               "\"simplices\": {}, \"vertices\": {}}},\n",
               n.cubes(), n.diamonds(), n.refined_diamonds(), n.simplices(), n.vertices());
    fmt::print(" \"storage_bytes\": [");
    for (int i = 0; i < s->storage_size(); ++i) {
      const client::v1::StorageBytes& b = s->storage(i);
      fmt::print("{}{{\"form\": \"{}\", \"sst_bytes\": {}, \"memtable_bytes\": {}, "
                 "\"total_bytes\": {}, \"bytes_per_simplex\": {}}}",
                 i ? ", " : "", StorageFormName(b.form()), b.sst_bytes(), b.memtable_bytes(),
                 b.total_bytes(), b.bytes_per_simplex());
    }
    fmt::print("]");
    if (ratio) fmt::print(",\n \"explicit_over_diamond\": {}", *ratio);
    fmt::print("}}\n");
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
