// diamesh upload --name N --cubes FILE.cubes [--chunk C]
// diamesh upload --name N --volume FILE.raw[.gz] [--dims X,Y,Z] [--type T]
//                [--endian little|big] [--padding clamp|zero|min] [--chunk C]
// diamesh upload --name N --volume FILE.nrrd|FILE.nhdr [--padding ...]
//                [server flags]
//
// A raw volume's dims and type come from the flags or, without --dims, from
// a file name NAME_XxYxZ_TYPE.raw (as in /work/shared/data). Progress on
// stderr when it is a terminal.
#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "cli/file_io.h"
#include "cli/progress.h"
#include "cli/remote/server_commands.h"
#include "fmt/core.h"

namespace diamesh::cli {
namespace {

struct UploadFlags {
  ServerFlags server;
  std::string name;
  std::string cubes;
  std::string volume;
  std::string dims;
  std::string type;
  std::string endian;
  std::string padding = "clamp";
  size_t chunk = 0;
};

int RunUpload(const UploadFlags& o) {
  if (o.cubes.empty() == o.volume.empty()) {
    return ReportLocalError(
        absl::InvalidArgumentError("give exactly one of --cubes FILE and --volume FILE"));
  }
  if (!o.cubes.empty() && (!o.dims.empty() || !o.type.empty() || !o.endian.empty())) {
    return ReportLocalError(absl::InvalidArgumentError(
        "--dims, --type, --endian and --padding are for --volume"));
  }
  absl::StatusOr<client::MeshClient> c = ConnectWithFlags(o.server);
  if (!c.ok()) return ReportLocalError(c.status());
  if (!o.cubes.empty()) {
    absl::StatusOr<CubeMesh> cubes = ReadCubesFile(o.cubes);
    if (!cubes.ok()) return ReportLocalError(cubes.status());
    Progress progress("uploading cubes");
    auto r = c->UploadCubes(o.name, *cubes, o.chunk,
                            [&](uint64_t done, uint64_t total) { progress.Update(done, total); });
    progress.Done();
    if (!r.ok()) return ReportRpcError(r.status());
    fmt::print("uploaded {} cubes from {}: {}\n", r->cubes_received(), o.cubes,
               DescribeMesh(r->mesh()));
    return kExitOk;
  }
  absl::StatusOr<ScalarField> field = ReadVolumeFile({o.volume, o.dims, o.type, o.endian});
  if (!field.ok()) return ReportLocalError(field.status());
  std::vector<int64_t> dims(field->size.begin(), field->size.begin() + field->dim);
  const client::v1::Padding padding = o.padding == "zero" ? client::v1::PADDING_ZERO
                                      : o.padding == "min" ? client::v1::PADDING_MIN
                                                           : client::v1::PADDING_CLAMP;
  Progress progress("uploading samples");
  auto r = c->UploadVolume(o.name, dims, field->values, padding, o.chunk,
                           [&](uint64_t done, uint64_t total) { progress.Update(done, total); });
  progress.Done();
  if (!r.ok()) return ReportRpcError(r.status());
  fmt::print("uploaded {} samples ({}) from {}: {}\n", r->samples_received(),
             ShapeToString(*field), o.volume, DescribeMesh(r->mesh()));
  return kExitOk;
}

}  // namespace

Command AddUploadCommand(CLI::App& app) {
  auto o = std::make_shared<UploadFlags>();
  CLI::App* sub = app.add_subcommand(
      "upload", "Upload the cubes of a CUBES mesh, or the samples of a mesh's field");
  sub->add_option("--name", o->name, "the mesh")->required();
  sub->add_option("--cubes", o->cubes, "a .cubes file: replaces the mesh's cubes");
  sub->add_option("--volume", o->volume,
                  "a raw volume (.raw, .raw.gz) or NRRD (.nrrd, .nhdr): the field's samples");
  sub->add_option("--dims", o->dims, "raw volume: samples per axis, X,Y,Z (x fastest)");
  sub->add_option("--type", o->type, "raw volume: uint8, uint16 or float32")
      ->check(CLI::IsMember({"uint8", "uint16", "float32"}));
  sub->add_option("--endian", o->endian, "raw volume: little (default) or big")
      ->check(CLI::IsMember({"little", "big"}));
  sub->add_option("--padding", o->padding,
                  "how the server pads a volume smaller than the grid: clamp, zero or min")
      ->capture_default_str()
      ->check(CLI::IsMember({"clamp", "zero", "min"}));
  sub->add_option("--chunk", o->chunk,
                  "cubes (default 65536) or samples (default 1048576) per message");
  AddServerFlags(sub, o->server);
  return {sub, [o] { return RunUpload(*o); }};
}

}  // namespace diamesh::cli
