#include "cli/file_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <iterator>
#include <optional>
#include <string_view>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "core/field/volume_reader.h"
#include "core/io/cubes_format.h"
#include "core/io/simplices_format.h"
#include "core/encoding/diamond_encoding.h"
#include "core/io/vtu_writer.h"

namespace diamesh::cli {
namespace {

bool stdout_carries_data = false;

// An open input: the file, or stdin for "-".
struct Input {
  std::ifstream file;
  std::istream* stream = nullptr;
  std::string name;  // for messages: the path, or "<stdin>"
};

// Opens path for reading or says why not.
absl::Status OpenInput(const std::string& path, Input& in) {
  if (path == kStdio) {
    in.stream = &std::cin;
    in.name = "<stdin>";
    return absl::OkStatus();
  }
  in.name = path;
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    return absl::InvalidArgumentError(
        absl::StrCat("cannot read '", path, "': it is a directory"));
  }
  errno = 0;
  in.file.open(path, std::ios::binary);
  if (!in.file) {
    const int err = errno;
    return absl::NotFoundError(absl::StrCat("cannot open '", path, "': ",
                                            err ? std::strerror(err) : "unknown error"));
  }
  in.stream = &in.file;
  return absl::OkStatus();
}

}  // namespace

std::FILE* StatusOut() { return stdout_carries_data ? stderr : stdout; }

absl::Status RefuseStdio(std::string_view flag, const std::string& path) {
  if (path != kStdio) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(
      std::string(flag), " '-': this flag needs a file name (stdin and stdout are for "
                         "meshes, cubes and .diamonds)"));
}

absl::StatusOr<CubeMesh> ReadCubesFile(const std::string& path,
                                       std::vector<int64_t>* line_numbers) {
  Input in;
  if (absl::Status st = OpenInput(path, in); !st.ok()) return st;
  return ReadCubes(*in.stream, in.name, line_numbers);
}

bool IsDiamondsPath(const std::string& path) {
  constexpr std::string_view kMagic = "DIAMONDS";
  if (path.ends_with(".diamonds")) return true;
  if (path == kStdio) return false;  // stdin cannot be peeked at
  std::ifstream in(path, std::ios::binary);
  char head[8] = {};
  if (!in.read(head, sizeof(head))) return false;
  return std::string_view(head, sizeof(head)) == kMagic;
}

absl::StatusOr<DiamondFile> ReadDiamondsFile(const std::string& path) {
  Input in;
  if (absl::Status st = OpenInput(path, in); !st.ok()) return st;
  std::string bytes((std::istreambuf_iterator<char>(*in.stream)),
                    std::istreambuf_iterator<char>());
  if (in.stream->bad()) return absl::DataLossError(absl::StrCat(in.name, ": read error"));
  // A file cut inside the magic number is truncated, not some other file.
  constexpr std::string_view kMagic = "DIAMONDS";
  if (bytes.size() < kMagic.size() && kMagic.starts_with(bytes)) {
    return absl::InvalidArgumentError(absl::StrCat(
        in.name, ": truncated: ", bytes.size(), " bytes is shorter than the header"));
  }
  return ParseDiamonds(bytes, in.name);
}

absl::StatusOr<ScalarField> ReadVolumeFile(const VolumeFileSpec& v, std::string* description) {
  namespace fs = std::filesystem;
  if (absl::Status st = RefuseStdio("--volume", v.path); !st.ok()) return st;
  std::string ignored;
  if (description == nullptr) description = &ignored;
  std::error_code ec;
  if (fs::is_directory(v.path, ec)) {
    return absl::InvalidArgumentError(
        absl::StrCat("cannot read '", v.path, "': it is a directory"));
  }
  std::ifstream in(v.path, std::ios::binary);
  if (!in) {
    return absl::NotFoundError(
        absl::StrCat("cannot open '", v.path, "': ", std::strerror(errno)));
  }
  if (v.path.ends_with(".nrrd") || v.path.ends_with(".nhdr")) {
    if (!v.dims.empty() || !v.type.empty() || !v.endian.empty()) {
      return absl::InvalidArgumentError(
          "--dims, --type and --endian are for raw volumes; a NRRD header gives them");
    }
    *description = "NRRD";
    const fs::path dir = fs::path(v.path).parent_path();
    return ReadNrrd(in, v.path,
                    [dir](std::string name) -> absl::StatusOr<std::unique_ptr<std::istream>> {
                      fs::path p(name);
                      if (p.is_relative()) p = dir / p;
                      auto s = std::make_unique<std::ifstream>(p, std::ios::binary);
                      if (!*s) {
                        return absl::NotFoundError(absl::StrCat(
                            "cannot open '", p.string(), "': ", std::strerror(errno)));
                      }
                      return std::unique_ptr<std::istream>(std::move(s));
                    });
  }
  RawVolumeSpec spec;
  if (v.dims.empty()) {
    std::optional<RawVolumeSpec> named = RawVolumeSpecFromName(v.path);
    if (!named) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--dims and --type are required: '", v.path,
          "' is not named NAME_XxYxZ_TYPE.raw[.gz]"));
    }
    spec = *named;
  } else {
    std::string text = v.dims;
    for (char& ch : text) {
      if (ch == 'x') ch = ',';
    }
    for (absl::string_view part : absl::StrSplit(text, ',')) {
      int64_t n = 0;
      if (!absl::SimpleAtoi(part, &n) || n < 1) {
        return absl::InvalidArgumentError(absl::StrCat(
            "--dims '", v.dims, "': '", part, "' is not a positive integer"));
      }
      spec.dims.push_back(n);
    }
    if (spec.dims.size() < kMinDim || spec.dims.size() > kMaxDim) {
      return absl::InvalidArgumentError(absl::StrCat("--dims '", v.dims, "': ", spec.dims.size(),
                                                     " values; expected ", kMinDim, " to ",
                                                     kMaxDim));
    }
    if (v.type.empty()) {
      return absl::InvalidArgumentError(
          "--type (uint8, uint16 or float32) is required with --dims");
    }
  }
  if (!v.type.empty()) {
    std::optional<SampleType> type = ParseSampleType(v.type);
    if (!type) {
      return absl::InvalidArgumentError(
          absl::StrCat("--type '", v.type, "': expected uint8, uint16 or float32"));
    }
    spec.type = *type;
  }
  if (!v.endian.empty()) {
    std::optional<Endian> endian = ParseEndian(v.endian);
    if (!endian) {
      return absl::InvalidArgumentError(
          absl::StrCat("--endian '", v.endian, "': expected little or big"));
    }
    spec.endian = *endian;
  }
  *description = std::string(SampleTypeName(spec.type));
  if (spec.type != SampleType::kUint8) {
    absl::StrAppend(description, spec.endian == Endian::kLittle ? " little" : " big",
                    "-endian");
  }
  return ReadRawVolume(in, v.path, spec);
}

absl::StatusOr<SimplexMesh> ReadSimplicesFile(const std::string& path) {
  Input in;
  if (absl::Status st = OpenInput(path, in); !st.ok()) return st;
  return ReadSimplices(*in.stream, in.name);
}

OutputFile::OutputFile(const std::string& path) : path_(path), tmp_(path + ".tmp") {}

absl::StatusOr<std::unique_ptr<OutputFile>> OutputFile::Create(const std::string& path) {
  if (path == kStdio) {
    if (stdout_carries_data) {
      return absl::InvalidArgumentError("two outputs are '-': stdout carries one");
    }
    stdout_carries_data = true;
    std::unique_ptr<OutputFile> f(new OutputFile(path));
    f->to_stdout_ = true;
    return f;
  }
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    return absl::InvalidArgumentError(
        absl::StrCat("cannot write '", path, "': it is a directory"));
  }
  auto refuse = [&](int err, std::string_view why = "") {
    return absl::InvalidArgumentError(absl::StrCat(
        "cannot write '", path, "': ", err ? std::strerror(err) : "cannot create the file",
        std::string(why)));
  };
  // The file itself decides first: the temporary beside it could fail for
  // another reason (on /proc, "no such file" for a file that exists).
  struct stat st {};
  const bool exists = ::stat(path.c_str(), &st) == 0;
  if (exists) {
    // Opened for writing without truncating: what writing it would meet.
    const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC | O_NONBLOCK);
    if (fd < 0) {
      const int err = errno;
      return refuse(err, err == EACCES ? " (the file is read-only; it is kept)" : "");
    }
    ::close(fd);
  }
  std::unique_ptr<OutputFile> f(new OutputFile(path));
  errno = 0;
  f->out_.open(f->tmp_, std::ios::binary | std::ios::trunc);
  if (!f->out_) {
    const int err = errno;
    const std::filesystem::path dir = std::filesystem::path(path).parent_path();
    const std::string d = dir.empty() ? "." : dir.string();
    if (::access(d.c_str(), W_OK) != 0) return refuse(errno, absl::StrCat(" (in '", d, "')"));
    if (!exists) return refuse(err);
    // The file is there and writable, but nothing can be made beside it
    // (a file of /proc, say): the output goes to a temporary first.
    return absl::InvalidArgumentError(
        absl::StrCat("cannot write '", path, "': its temporary '", f->tmp_, "' cannot be created (",
                     err ? std::strerror(err) : "unknown error",
                     "); outputs are written beside their file, then renamed onto it"));
  }
  // The new file keeps the mode of the one it replaces.
  if (exists) ::chmod(f->tmp_.c_str(), st.st_mode & 0777);
  return f;
}

absl::Status OutputFile::Commit() {
  if (to_stdout_) {
    std::cout.flush();
    committed_ = true;
    if (!std::cout) return absl::DataLossError("cannot write to stdout");
    return absl::OkStatus();
  }
  errno = 0;
  out_.flush();
  out_.close();
  if (out_.fail()) {
    const int err = errno;
    std::remove(tmp_.c_str());
    return absl::DataLossError(absl::StrCat("cannot write '", path_, "': ",
                                            err ? std::strerror(err) : "write failed"));
  }
  std::error_code ec;
  std::filesystem::rename(tmp_, path_, ec);
  if (ec) {
    std::remove(tmp_.c_str());
    return absl::DataLossError(
        absl::StrCat("cannot write '", path_, "': ", ec.message()));
  }
  committed_ = true;
  return absl::OkStatus();
}

OutputFile::~OutputFile() {
  if (!committed_ && !to_stdout_) {
    out_.close();
    std::remove(tmp_.c_str());
  }
}

void AddSliceFlags(CLI::App* sub, SliceFlags& flags) {
  sub->add_option("--slice", flags.slices,
                  "AXIS=VALUE (repeatable): cut the mesh exactly by the plane x_AXIS = VALUE "
                  "(AXIS 1..d or x, y, z, t; VALUE in [0, 1]) before writing .vtu, one dim less "
                  "per cut, so that d > 3 can be viewed");
  sub->add_option("--series", flags.series,
                  "AXIS=FRAMES: write --out F.pvd, a time series of FRAMES cuts x_AXIS = const "
                  "over the mesh's extent (F_0000.vtu, ...), for ParaView");
}

absl::StatusOr<MeshFormat> MeshFormatOf(std::string_view flag, const std::string& path) {
  if (path.ends_with(".simplices") || path == kStdio) return MeshFormat::kSimplices;
  if (path.ends_with(".vtu")) return MeshFormat::kVtu;
  if (path.ends_with(".pvd")) return MeshFormat::kPvd;
  if (path.ends_with(".diamonds")) return MeshFormat::kDiamonds;
  return absl::InvalidArgumentError(
      absl::StrCat(std::string(flag), " '", path,
                   "': unknown extension; a mesh is written as .simplices "
                   "(diamesh's text format), .vtu (VTK, for ParaView and meshio), .pvd (a "
                   "series of .vtu slices, with --series) or .diamonds (the diamond "
                   "encoding), or '-' for .simplices on stdout"));
}

absl::Status CheckMeshOutputPaths(const std::string& out, const std::string& vtu_path) {
  if (!vtu_path.empty() && vtu_path == out) {
    return absl::InvalidArgumentError(
        absl::StrCat("--vtu and --out name the same file '", out, "'"));
  }
  if (absl::StatusOr<MeshFormat> f = MeshFormatOf("--out", out); !f.ok()) return f.status();
  if (!vtu_path.empty() && !vtu_path.ends_with(".vtu") && vtu_path != kStdio) {
    return absl::InvalidArgumentError(absl::StrCat("--vtu '", vtu_path, "': expected a .vtu file"));
  }
  return absl::OkStatus();
}

absl::StatusOr<MeshOutputFiles> CreateMeshOutputFiles(const std::string& out,
                                                      const std::string& vtu_path, int dim,
                                                      bool ascii, const SliceFlags& slices) {
  if (absl::Status st = CheckMeshOutputPaths(out, vtu_path); !st.ok()) return st;
  struct Wanted {
    const char* flag;
    std::string path;
    MeshFormat format;
  };
  std::vector<Wanted> wanted = {{"--out", out, *MeshFormatOf("--out", out)}};
  if (!vtu_path.empty()) wanted.push_back({"--vtu", vtu_path, MeshFormat::kVtu});
  MeshOutputFiles files;
  files.vtu.encoding = ascii ? VtuOptions::Encoding::kAscii : VtuOptions::Encoding::kZlib;
  for (const std::string& text : slices.slices) {
    absl::StatusOr<AxisCut> cut = ParseAxisCut(text, dim);
    if (!cut.ok()) return absl::InvalidArgumentError(absl::StrCat("--", cut.status().message()));
    files.slices.push_back(*cut);
  }
  if (!slices.series.empty()) {
    const size_t eq = slices.series.find('=');
    int64_t frames = 0;
    absl::StatusOr<int> axis = ParseAxisName(slices.series.substr(0, eq), dim);
    if (eq == std::string::npos || !axis.ok() ||
        !absl::SimpleAtoi(slices.series.substr(eq + 1), &frames) || frames < 2 ||
        frames > 10000) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--series '", slices.series, "': expected AXIS=FRAMES, AXIS 1..", dim,
          " or x, y, z, t and FRAMES in [2, 10000]"));
    }
    files.series_axis = *axis;
    files.series_frames = static_cast<int>(frames);
  }
  {
    std::vector<bool> cut_axis(dim, false);
    for (const AxisCut& c : files.slices) {
      if (cut_axis[c.axis]) {
        return absl::InvalidArgumentError(absl::StrCat("--slice: axis ", c.axis + 1, " is cut twice"));
      }
      cut_axis[c.axis] = true;
    }
    if (files.series_axis && cut_axis[*files.series_axis]) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--series: axis ", *files.series_axis + 1, " is also cut by --slice"));
    }
  }
  const int cuts = static_cast<int>(files.slices.size()) + (files.series_axis ? 1 : 0);
  const int cut_dim = dim - cuts;
  for (const Wanted& w : wanted) {
    if ((w.format == MeshFormat::kSimplices || w.format == MeshFormat::kDiamonds) && cuts > 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          w.flag, " '", w.path, "': a slice's points are off the grid that .simplices holds: "
          "write .vtu (or .pvd with --series)"));
    }
    if (w.format == MeshFormat::kPvd && !files.series_axis) {
      return absl::InvalidArgumentError(
          absl::StrCat(w.flag, " '", w.path, "': a .pvd is a series of slices: give --series AXIS=FRAMES"));
    }
    if (w.format != MeshFormat::kPvd && files.series_axis) {
      return absl::InvalidArgumentError(absl::StrCat(
          w.flag, " '", w.path, "': --series writes a .pvd (--out F.pvd)",
          w.flag == std::string("--vtu") ? "; --vtu cannot go with it" : ""));
    }
    const bool vtk = w.format == MeshFormat::kVtu || w.format == MeshFormat::kPvd;
    if (vtk && cut_dim != 2 && cut_dim != 3) {
      return absl::InvalidArgumentError(absl::StrCat(
          w.flag, " '", w.path, "': .vtu holds dim 2 or 3; the mesh has dim ", dim,
          cuts > 0 ? absl::StrCat(", ", cut_dim, " after ", cuts, " cuts") : "",
          dim > 3 ? absl::StrCat(" (cut it with --slice t=VALUE or --series t=FRAMES, once per "
                                 "dim above 3, or write .simplices)")
                  : " (write .simplices)"));
    }
  }
  for (Wanted& w : wanted) {
    absl::StatusOr<std::unique_ptr<OutputFile>> file = OutputFile::Create(w.path);
    if (!file.ok()) return file.status();
    files.files.push_back({w.format, std::move(*file)});
  }
  return files;
}

namespace {

// The .pvd's frames: FRAMES cuts spread evenly over the mesh's extent on
// the series axis (both ends included), each written as STEM_NNNN.vtu
// beside the .pvd, which lists them with their values as time steps.
absl::Status WriteSeries(const SimplexMesh& mesh, const MeshOutputFiles& files,
                         const std::vector<float>& values, OutputFile& pvd) {
  const int d = mesh.dim, axis = *files.series_axis, n = files.series_frames;
  uint32_t lo = UINT32_MAX, hi = 0;
  for (size_t v = 0; v < mesh.num_vertices(); ++v) {
    lo = std::min(lo, mesh.coords[v * d + axis]);
    hi = std::max(hi, mesh.coords[v * d + axis]);
  }
  if (lo > hi) lo = hi = 0;
  const std::filesystem::path path(pvd.path());
  const std::string stem = path.stem().string();
  std::vector<PvdDataSet> sets;
  for (int i = 0; i < n; ++i) {
    // (lo + i (hi - lo) / (n - 1)) / 2^grid, as a fraction.
    AxisCut cut{axis, int64_t{lo} * (n - 1) + int64_t{i} * (hi - lo),
                int64_t{n - 1} << mesh.grid};
    std::vector<AxisCut> cuts = files.slices;
    cuts.push_back(cut);
    absl::StatusOr<PointMesh> slice = SliceMesh(mesh, cuts, values);
    if (!slice.ok()) return slice.status();
    const std::string name = absl::StrCat(stem, "_", absl::Dec(i, absl::kZeroPad4), ".vtu");
    absl::StatusOr<std::unique_ptr<OutputFile>> frame =
        OutputFile::Create((path.parent_path() / name).string());
    if (!frame.ok()) return frame.status();
    if (absl::Status st = WriteVtu(*slice, (*frame)->stream(), files.vtu); !st.ok()) return st;
    if (absl::Status st = (*frame)->Commit(); !st.ok()) return st;
    sets.push_back({cut.value(), name});
  }
  WritePvd(sets, pvd.stream());
  return absl::OkStatus();
}

}  // namespace

bool OnlyDiamondsOutputs(const MeshOutputFiles& files) {
  return std::all_of(files.files.begin(), files.files.end(),
                     [](const MeshOutputFiles::File& f) { return f.format == MeshFormat::kDiamonds; });
}

absl::Status WriteDiamondsOutputFiles(const DiamondRecords& records, MeshOutputFiles& files) {
  const DiamondFile file{files.family, records};
  for (MeshOutputFiles::File& f : files.files) WriteDiamonds(file, f.file->stream());
  for (MeshOutputFiles::File& f : files.files) {
    if (absl::Status st = f.file->Commit(); !st.ok()) return st;
  }
  return absl::OkStatus();
}

absl::Status WriteMeshOutputFiles(const SimplexMesh& mesh, MeshOutputFiles& files,
                                  const std::vector<float>* point_values) {
  const std::vector<float> no_values;
  const std::vector<float>& values = point_values ? *point_values : no_values;
  for (MeshOutputFiles::File& f : files.files) {
    if (f.format == MeshFormat::kPvd) {
      if (absl::Status st = WriteSeries(mesh, files, values, *f.file); !st.ok()) return st;
    } else if (f.format == MeshFormat::kVtu && !files.slices.empty()) {
      absl::StatusOr<PointMesh> slice = SliceMesh(mesh, files.slices, values);
      if (!slice.ok()) return slice.status();
      if (absl::Status st = WriteVtu(*slice, f.file->stream(), files.vtu); !st.ok()) return st;
    } else if (f.format == MeshFormat::kDiamonds) {
      // The encoding needs each simplex's diamond class (Triangulate's and
      // decode's meshes have it).
      absl::StatusOr<DiamondRecords> records = EncodeSimplices(mesh);
      if (!records.ok()) return records.status();
      WriteDiamonds(DiamondFile{files.family, std::move(*records)}, f.file->stream());
    } else if (f.format == MeshFormat::kVtu) {
      if (absl::Status st = WriteVtu(mesh, f.file->stream(), point_values, files.vtu); !st.ok()) {
        return st;
      }
    } else {
      WriteSimplices(mesh, f.file->stream());
    }
  }
  for (MeshOutputFiles::File& f : files.files) {
    if (absl::Status st = f.file->Commit(); !st.ok()) return st;
  }
  return absl::OkStatus();
}

}  // namespace diamesh::cli
