// File access for the CLI (core only sees streams). Messages name the file.
#ifndef DIAMESH_CLI_FILE_IO_H_
#define DIAMESH_CLI_FILE_IO_H_

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/encoding/diamond_file.h"
#include "core/field/scalar_field.h"
#include "core/grid/cube_mesh.h"
#include "core/grid/simplex_mesh.h"
#include "core/io/vtu_writer.h"
#include "core/surface/axis_slice.h"
#include "CLI/CLI.hpp"

namespace diamesh::cli {

// "-" as a file flag: stdin for an input, stdout for an output. Inputs read
// as their flag's one format (--in of balance and triangulate: .cubes;
// --in of decode: .diamonds; --mesh: .simplices); an output mesh is
// .simplices (--vtu -: .vtu). Messages call stdin "<stdin>".
inline constexpr std::string_view kStdio = "-";

// Where a command's status lines go: stdout, or stderr once an output is
// "-" (stdout then carries the data).
std::FILE* StatusOut();

// INVALID_ARGUMENT "FLAG '-': this flag needs a file name" for "-" (flags
// whose file cannot be a stream: table1's prefixes, volumes, tokens).
absl::Status RefuseStdio(std::string_view flag, const std::string& path);

// [in] path: a .cubes file. [out] line_numbers: as ReadCubes.
// Errors: "cannot open 'PATH': reason", or ReadCubes's "PATH:LINE: ...".
absl::StatusOr<CubeMesh> ReadCubesFile(const std::string& path,
                                       std::vector<int64_t>* line_numbers = nullptr);

// [in] path: a .simplices file. Errors as ReadCubesFile.
absl::StatusOr<SimplexMesh> ReadSimplicesFile(const std::string& path);

// True if path should be read as a .diamonds file: it starts with the magic
// bytes "DIAMONDS", or (whatever it holds) its name ends in ".diamonds".
bool IsDiamondsPath(const std::string& path);

// [in] path: a .diamonds file. Errors: "cannot open 'PATH': reason", or
// "PATH: reason" (ReadDiamonds's message: bad magic, truncated, checksum...).
absl::StatusOr<DiamondFile> ReadDiamondsFile(const std::string& path);

// How to read a volume file: a raw volume (.raw, .raw.gz) or NRRD (.nrrd
// with data, .nhdr with a detached data file). The flags are the CLI's
// --dims X,Y,Z (or XxYxZ), --type and --endian; empty when not given.
struct VolumeFileSpec {
  std::string path;
  std::string dims;
  std::string type;    // uint8, uint16 or float32 (already checked by CLI11)
  std::string endian;  // little or big
};

// A raw volume's shape and type come from the flags or, without --dims, from
// a file name NAME_XxYxZ_TYPE.raw[.gz] (--type then overrides the name's).
// The flags are refused for NRRD, whose header gives them.
// [out] description (optional): "NRRD", "uint8", "uint16 big-endian", ...
// Errors name the file or the flag: a directory, a missing file, bad
// --dims, a missing --type, and ReadRawVolume's and ReadNrrd's errors.
absl::StatusOr<ScalarField> ReadVolumeFile(const VolumeFileSpec& spec,
                                           std::string* description = nullptr);

// An output file written as PATH.tmp and renamed over PATH by Commit(), so
// that a failed run leaves no half-written PATH. The temporary is removed
// when the object goes away uncommitted. "-" is stdout (at most one output
// per process); Commit() flushes it.
class OutputFile {
 public:
  // [in] path: the final path. Errors: "cannot write 'PATH': reason".
  static absl::StatusOr<std::unique_ptr<OutputFile>> Create(const std::string& path);
  ~OutputFile();

  const std::string& path() const { return path_; }
  std::ostream& stream() { return to_stdout_ ? std::cout : out_; }
  // Flushes and closes the temporary, checks that every write succeeded and
  // renames it to path(). Errors: "cannot write 'PATH': reason".
  absl::Status Commit();

 private:
  explicit OutputFile(const std::string& path);
  std::string path_;
  std::string tmp_;
  std::ofstream out_;
  bool committed_ = false;
  bool to_stdout_ = false;
};

// The formats a mesh is written in, chosen by the file's extension: one
// rule for every command that writes a mesh.
enum class MeshFormat { kSimplices, kVtu, kPvd, kDiamonds };
// INVALID_ARGUMENT naming the flag and listing the known extensions when
// path has none of them.
absl::StatusOr<MeshFormat> MeshFormatOf(std::string_view flag, const std::string& path);

// --slice AXIS=VALUE (repeatable) and --series AXIS=FRAMES: a mesh of any
// dim written as .vtu by exact cuts (core/surface/axis_slice.h), or as a
// .pvd time series of FRAMES cuts spread over the mesh's extent on AXIS.
struct SliceFlags {
  std::vector<std::string> slices;
  std::string series;
};
void AddSliceFlags(CLI::App* sub, SliceFlags& flags);

// The checks of CreateMeshOutputFiles that need no mesh (extensions, the
// two flags naming one file), for a command to make before it reads input.
absl::Status CheckMeshOutputPaths(const std::string& out, const std::string& vtu_path);

// A mesh's outputs, created before the work, so that a bad path fails
// early; written and committed together afterwards.
struct MeshOutputFiles {
  struct File {
    MeshFormat format;
    std::unique_ptr<OutputFile> file;
  };
  std::vector<File> files;
  VtuOptions vtu;  // how .vtu files are written
  std::vector<AxisCut> slices;  // cut every .vtu and every .pvd frame
  std::optional<int> series_axis;  // the .pvd's, 0-based
  int series_frames = 0;
  MeshFamily family = MeshFamily::kCubeTriangulation;  // of a .diamonds output
};

// [in] out: the --out path, in the format its extension names; vtu_path:
// empty, or a --vtu path (a .vtu besides out); dim: the mesh's (.vtu holds
// 2 and 3, after the slices); ascii: .vtu as ASCII rather than
// zlib-compressed binary. INVALID_ARGUMENT for an unknown extension, a .vtu
// of another dim, bad slices (a .simplices cannot hold one; a .pvd needs
// --series and --series a .pvd), or both flags naming one file; otherwise
// OutputFile::Create's errors.
absl::StatusOr<MeshOutputFiles> CreateMeshOutputFiles(const std::string& out,
                                                      const std::string& vtu_path, int dim,
                                                      bool ascii = false,
                                                      const SliceFlags& slices = {});

// Whether every file is a .diamonds one: then the records are all that is
// written, and WriteDiamondsOutputFiles writes them without a mesh.
bool OnlyDiamondsOutputs(const MeshOutputFiles& files);
// [in] records valid; files: OnlyDiamondsOutputs. Writes and commits.
absl::Status WriteDiamondsOutputFiles(const DiamondRecords& records, MeshOutputFiles& files);

// Writes mesh to every file (with point_values, one per vertex, as the
// .vtu point data "value" when not null; cut by the slices) and commits
// them; a .pvd's frames are OUT_0000.vtu, ... beside it. Errors: the
// writers', SliceMesh's, or OutputFile::Commit's.
absl::Status WriteMeshOutputFiles(const SimplexMesh& mesh, MeshOutputFiles& files,
                                  const std::vector<float>* point_values = nullptr);

}  // namespace diamesh::cli

#endif  // DIAMESH_CLI_FILE_IO_H_
