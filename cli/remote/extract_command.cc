// diamesh extract --name N --out M.simplices|M.vtu [--version V]
//                 [--box lo_1,..,lo_d,hi_1,..,hi_d] [--lod-error E]
//                 [--source diamond|explicit] [--chunk N] [--values]
//                 [server flags]
//
// Writes the mesh at one version (atomically: OUT.tmp renamed over OUT).
// With --values the vertex values are also written to OUT.values:
//   diamesh-values 1
//   vertices V
//   v                    V lines, in the order of the mesh's vertices
// Progress on stderr when it is a terminal.
#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "cli/file_io.h"
#include "cli/progress.h"
#include "cli/remote/server_commands.h"
#include "core/encoding/diamond_file.h"
#include "core/io/simplices_format.h"
#include "core/io/vtu_writer.h"
#include "fmt/core.h"
#include "fmt/format.h"

namespace diamesh::cli {
namespace {

namespace v1 = client::v1;

struct ExtractFlags {
  ServerFlags server;
  std::string name;
  std::string out;
  uint64_t version = 0;
  std::string box;
  double lod_error = 0;
  std::string source = "diamond";
  uint32_t chunk = 0;
  bool values = false;
  bool ascii = false;
  SliceFlags slices;
};

int RunExtract(const ExtractFlags& o) {
  absl::StatusOr<MeshFormat> format = MeshFormatOf("--out", o.out);
  if (!format.ok()) return ReportLocalError(format.status());
  // .vtu and .pvd carry the values as point data; .simplices has OUT.values.
  const bool vtu = *format == MeshFormat::kVtu || *format == MeshFormat::kPvd;
  if (o.values && o.out == kStdio) {
    return ReportLocalError(absl::InvalidArgumentError(
        "--values with --out -: the values go to OUT.values beside a .simplices file; give "
        "--out a file name, or write .vtu, whose point data holds them"));
  }
  const bool records = *format == MeshFormat::kDiamonds;
  if (records && (o.values || o.source == "explicit")) {
    return ReportLocalError(absl::InvalidArgumentError(absl::StrCat(
        "--out '", o.out, "': a .diamonds file holds the diamond store's records, without "
        "values: drop ", o.values ? "--values" : "--source explicit")));
  }
  if (!(o.lod_error >= 0)) {
    return ReportLocalError(absl::InvalidArgumentError(
        absl::StrCat("--lod-error ", o.lod_error, " is negative")));
  }
  v1::ExtractRequest r;
  r.set_name(o.name);
  r.set_version(o.version);
  if (!o.box.empty()) {
    absl::StatusOr<v1::Box> b = ParseBox(o.box, "--box");
    if (!b.ok()) return ReportLocalError(b.status());
    *r.mutable_box() = *b;
  }
  r.set_lod_error(o.lod_error);
  r.set_source(o.source == "explicit" ? v1::EXTRACT_SOURCE_EXPLICIT
                                      : v1::EXTRACT_SOURCE_DIAMOND);
  r.set_chunk_simplices(o.chunk);
  r.set_with_values(o.values);
  absl::StatusOr<client::MeshClient> c = ConnectWithFlags(o.server);
  if (!c.ok()) return ReportLocalError(c.status());
  absl::StatusOr<v1::Mesh> mesh = c->GetMesh(o.name);
  if (!mesh.ok()) return ReportRpcError(mesh.status());
  // Created before the work: a bad path or a .vtu of dim > 3 fails first.
  absl::StatusOr<MeshOutputFiles> outputs = CreateMeshOutputFiles(o.out, "", mesh->dim(), o.ascii, o.slices);
  if (!outputs.ok()) return ReportLocalError(outputs.status());
  // The whole current mesh: GetMesh's counts size the arrays once.
  client::ExtractSizeHint hint;
  if (o.box.empty() && o.lod_error == 0 && o.version == 0) {
    hint = {mesh->counts().simplices()};
  }
  if (records) {
    // The records as the server sends them: no simplex is expanded.
    Progress progress("extracting diamond records");
    absl::StatusOr<client::ExtractedRecords> got = c->ExtractRecords(
        r, [&](uint64_t done, uint64_t total) { progress.Update(done, total); }, hint);
    progress.Done();
    if (!got.ok()) return ReportRpcError(got.status());
    if (got->records.dim == 0) {  // nothing in the box
      got->records.dim = mesh->dim();
      got->records.grid = mesh->grid();
    }
    const int64_t simplices = CountSimplices(got->records, 0, got->records.size());
    const size_t n = got->records.size();
    outputs->family = mesh->kind() == v1::MESH_KIND_DIAMONDS ? MeshFamily::kDiamondMesh
                                                             : MeshFamily::kCubeTriangulation;
    if (absl::Status st = WriteDiamondsOutputFiles(got->records, *outputs); !st.ok()) {
      return ReportLocalError(st);
    }
    fmt::print(StatusOut(), "extracted {} diamond records ({} simplices) of {} at version {} into {}\n",
               n, simplices, o.name, got->version, o.out);
    return kExitOk;
  }
  Progress progress("extracting simplices");
  absl::StatusOr<client::ExtractedMesh> got = c->ExtractToMesh(
      r, [&](uint64_t done, uint64_t total) { progress.Update(done, total); }, hint);
  progress.Done();
  if (!got.ok()) return ReportRpcError(got.status());
  SimplexMesh& m = got->mesh;
  if (m.dim == 0) {  // nothing in the box
    m.dim = mesh->dim();
    m.grid = mesh->grid();
  }
  // Values: a .vtu's point data "value"; beside a .simplices, OUT.values.
  const bool have_values = !got->vertex_values.empty();
  std::unique_ptr<OutputFile> values_out;
  if (o.values && !vtu) {
    absl::StatusOr<std::unique_ptr<OutputFile>> vf = OutputFile::Create(o.out + ".values");
    if (!vf.ok()) return ReportLocalError(vf.status());
    values_out = std::move(*vf);
    std::string text = fmt::format("diamesh-values 1\nvertices {}\n", got->vertex_values.size());
    for (float v : got->vertex_values) fmt::format_to(std::back_inserter(text), "{}\n", v);
    values_out->stream() << text;
  }
  if (absl::Status st = WriteMeshOutputFiles(m, *outputs,
                                             vtu && have_values ? &got->vertex_values : nullptr);
      !st.ok()) {
    return ReportLocalError(st);
  }
  if (values_out) {
    if (absl::Status st = values_out->Commit(); !st.ok()) return ReportLocalError(st);
  }
  fmt::print(StatusOut(), "extracted {} simplices, {} vertices of {} at version {} into {}{}\n",
             m.num_simplices(), m.num_vertices(), o.name, got->version, o.out,
             values_out   ? absl::StrCat(" (values in ", o.out, ".values)")
             : vtu && have_values ? " (values as its point data \"value\")"
                                  : "");
  if (o.values && got->vertex_values.empty() && m.num_simplices() > 0) {
    fmt::print(stderr, "diamesh: note: the server sent no values (the mesh has no field)\n");
  }
  return kExitOk;
}

}  // namespace

Command AddExtractCommand(CLI::App& app) {
  auto o = std::make_shared<ExtractFlags>();
  CLI::App* sub = app.add_subcommand(
      "extract", "Extract a mesh's simplices at one version to .simplices or .vtu");
  sub->add_option("--name", o->name, "the mesh")->required();
  sub->add_option("--out", o->out, "the output: M.simplices or M.vtu")->required();
  sub->add_option("--version", o->version, "a recent version (default 0: the current one)");
  sub->add_option("--box", o->box,
                  "only the diamonds centred in the box lo_1,..,lo_d,hi_1,..,hi_d of [0,1]^d");
  sub->add_option("--lod-error", o->lod_error,
                  "diamonds only: a coarser level of detail for this error (0: full)");
  sub->add_option("--source", o->source, "read the diamond records or the explicit store")
      ->capture_default_str()
      ->check(CLI::IsMember({"diamond", "explicit"}));
  sub->add_option("--chunk", o->chunk, "simplices per message (0: the server's 65536)");
  sub->add_flag("--values", o->values,
                "also the vertex values: a .vtu's point data \"value\", or OUT.values beside a "
                ".simplices");
  sub->add_flag("--ascii", o->ascii, "a .vtu as ASCII, not zlib-compressed binary");
  AddSliceFlags(sub, o->slices);
  AddServerFlags(sub, o->server);
  return {sub, [o] { return RunExtract(*o); }};
}

}  // namespace diamesh::cli
