// diamesh upload --name N --cubes FILE.cubes [--chunk C]
// diamesh upload --name N --volume FILE.raw[.gz] [--dims X,Y,Z] [--type T]
//                [--endian little|big] [--padding clamp|zero|min] [--chunk C]
// diamesh upload --name N --volume FILE.nrrd|FILE.nhdr [--padding ...]
//                [server flags]
//
// A raw volume's dims and type come from the flags or, without --dims, from
// a file name NAME_XxYxZ_TYPE.raw (as in /work/shared/data). Progress on
// stderr when it is a terminal.
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "client/file_io.h"
#include "client/progress.h"
#include "client/server_commands.h"
#include "core/volume_reader.h"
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

absl::StatusOr<ScalarField> ReadVolume(const UploadFlags& o) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(o.volume, ec)) {
    return absl::InvalidArgumentError(absl::StrCat("cannot read '", o.volume,
                                                   "': it is a directory"));
  }
  std::ifstream in(o.volume, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open '", o.volume, "'"));
  const bool nrrd = o.volume.ends_with(".nrrd") || o.volume.ends_with(".nhdr");
  if (nrrd) {
    if (!o.dims.empty() || !o.type.empty() || !o.endian.empty()) {
      return absl::InvalidArgumentError(
          "--dims, --type and --endian are for raw volumes; a NRRD header gives them");
    }
    const fs::path dir = fs::path(o.volume).parent_path();
    return ReadNrrd(in, o.volume,
                    [dir](std::string name) -> absl::StatusOr<std::unique_ptr<std::istream>> {
                      fs::path p(name);
                      if (p.is_relative()) p = dir / p;
                      auto s = std::make_unique<std::ifstream>(p, std::ios::binary);
                      if (!*s) {
                        return absl::NotFoundError(
                            absl::StrCat("cannot open '", p.string(), "'"));
                      }
                      return std::unique_ptr<std::istream>(std::move(s));
                    });
  }
  RawVolumeSpec spec;
  if (o.dims.empty()) {
    std::optional<RawVolumeSpec> named = RawVolumeSpecFromName(o.volume);
    if (!named) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--dims is required: '", o.volume, "' is not named NAME_XxYxZ_TYPE.raw"));
    }
    spec = *named;
    if (!o.type.empty()) spec.type = *ParseSampleType(o.type);
  } else {
    std::string text = o.dims;
    for (char& ch : text) {
      if (ch == 'x') ch = ',';
    }
    absl::StatusOr<std::vector<uint32_t>> dims = ParseUintList(text, "--dims");
    if (!dims.ok()) return dims.status();
    if (dims->size() < kMinDim || dims->size() > kMaxDim) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--dims '", o.dims, "': ", dims->size(), " values; expected ", kMinDim, " to ",
          kMaxDim));
    }
    spec.dims.assign(dims->begin(), dims->end());
    if (o.type.empty()) {
      return absl::InvalidArgumentError("--type (uint8, uint16 or float32) is required with --dims");
    }
    spec.type = *ParseSampleType(o.type);
  }
  if (!o.endian.empty()) spec.endian = *ParseEndian(o.endian);
  return ReadRawVolume(in, o.volume, spec);
}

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
  absl::StatusOr<ScalarField> field = ReadVolume(o);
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
