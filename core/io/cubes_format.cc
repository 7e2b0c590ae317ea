#include "core/io/cubes_format.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "core/io/chunk_writer.h"
#include "core/io/line_reader.h"

namespace diamesh {
namespace {

// "L i_1 i_2 i_3" for dimension d.
std::string CubeLineSyntax(int d) {
  std::string s = "L";
  for (int k = 1; k <= d; ++k) absl::StrAppend(&s, " i_", k);
  return s;
}

}  // namespace

absl::StatusOr<CubeMesh> ReadCubes(std::istream& is, std::string_view source_name,
                                   std::vector<int64_t>* line_numbers) {
  LineReader r(is, source_name);
  if (absl::Status st = ReadHeaderLine(r, kCubesMagic, kCubesVersion,
                                       "diamesh-simplices");
      !st.ok()) {
    return st;
  }
  int64_t dim = 0;
  if (absl::Status st = ReadKeyLine(
          r, "dim", kMinDim, kMaxDim,
          absl::StrCat("'dim D' with D in [", kMinDim, ", ", kMaxDim, "]"),
          "the header", &dim);
      !st.ok()) {
    return st;
  }
  const int d = static_cast<int>(dim);
  const int max_level = MaxLevel(d);
  CubeMesh mesh{d, {}};
  std::vector<int64_t> lines;
  std::string_view f[kMaxDim + 2];
  while (r.Next()) {
    const int n = SplitFields(r.line(), f, kMaxDim + 2);
    if (n != d + 1) {
      std::string what = absl::StrCat(
          "expected a cube line '", CubeLineSyntax(d), "' with ", d + 1,
          " fields, got ", n, ": '", QuoteForMessage(r.line()), "'");
      if (!r.has_newline() && n < d + 1) {
        absl::StrAppend(&what, "; the input ends mid-line (truncated file?)");
      }
      return r.Error(what);
    }
    Cube c;
    int64_t level = 0;
    if (ParseIntResult p = ParseInt64(f[0], &level); p != ParseIntResult::kOk) {
      return r.Error(DescribeBadInt("level", f[0], p, false));
    }
    if (level < 0 || level > max_level) {
      return r.Error(absl::StrCat("level ", level, " is outside [0, ", max_level,
                                  "], the supported range for dim ", d));
    }
    c.level = static_cast<int>(level);
    for (int k = 0; k < d; ++k) {
      int64_t v = 0;
      if (ParseIntResult p = ParseInt64(f[k + 1], &v); p != ParseIntResult::kOk) {
        return r.Error(
            DescribeBadInt(absl::StrCat("index on axis ", k + 1), f[k + 1], p, false));
      }
      if (v < 0 || v >= (int64_t{1} << level)) {
        return r.Error(absl::StrCat("index ", v, " on axis ", k + 1,
                                    " is outside [0, 2^", level, ") for level ",
                                    level));
      }
      c.pos[k] = static_cast<uint32_t>(v);
    }
    mesh.cubes.push_back(c);
    lines.push_back(r.line_number());
  }
  if (mesh.cubes.empty()) {
    return r.EndOfInput(
        "the input ends after 'dim' with no cube lines (truncated file?)");
  }
  // A stream failure mid-way must not pass for a short mesh.
  if (r.failed()) return r.EndOfInput("");
  // Sorted once here, so that the tiling check and the balancer after it
  // take their linear paths; each cube keeps its line number.
  if (const std::vector<size_t> order = MortonPermutation(mesh); !order.empty()) {
    std::vector<Cube> cubes(order.size());
    std::vector<int64_t> cube_lines(order.size());
    for (size_t i = 0; i < order.size(); ++i) {
      cubes[i] = mesh.cubes[order[i]];
      cube_lines[i] = lines[order[i]];
    }
    mesh.cubes = std::move(cubes);
    lines = std::move(cube_lines);
  }
  if (std::optional<TilingError> e = FindTilingError(mesh)) {
    if (e->kind == TilingError::kOverlap) {
      return r.ErrorAt(lines[e->cube],
                       absl::StrCat(e->message, " on line ", lines[e->other]));
    }
    return r.ErrorAt(lines[e->cube], e->message);
  }
  if (line_numbers != nullptr) *line_numbers = std::move(lines);
  return mesh;
}

void WriteCubes(const CubeMesh& mesh, std::ostream& os) {
  const int d = mesh.dim;
  ChunkWriter w(os);
  w.Append(kCubesMagic);
  w.AppendChar(' ');
  w.AppendUint(kCubesVersion);
  w.Append("\ndim ");
  w.AppendUint(static_cast<uint64_t>(d));
  w.AppendChar('\n');
  for (const Cube& c : mesh.cubes) {
    w.AppendUint(static_cast<uint64_t>(c.level));
    for (int k = 0; k < d; ++k) {
      w.AppendChar(' ');
      w.AppendUint(c.pos[k]);
    }
    w.AppendChar('\n');
  }
  w.Flush();
}

}  // namespace diamesh
