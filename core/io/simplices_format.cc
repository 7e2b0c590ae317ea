#include "core/io/simplices_format.h"

#include <algorithm>
#include <cstdint>
#include <string>

#include "absl/strings/str_cat.h"
#include "core/io/chunk_writer.h"
#include "core/io/line_reader.h"

namespace diamesh {
namespace {

// Reserve no more than this many entries up front: a bogus count in a
// header must not allocate a huge array before the lines run out.
constexpr uint64_t kMaxReserve = uint64_t{1} << 24;

std::string Syntax(std::string_view prefix, int first, int last) {
  std::string s;
  for (int k = first; k <= last; ++k) {
    absl::StrAppend(&s, k == first ? "" : " ", std::string(prefix), k);
  }
  return s;
}

std::string TruncationHint(const LineReader& r, int got, int want) {
  return !r.has_newline() && got < want
             ? "; the input ends mid-line (truncated file?)"
             : "";
}

}  // namespace

absl::StatusOr<SimplexMesh> ReadSimplices(std::istream& is,
                                          std::string_view source_name) {
  LineReader r(is, source_name);
  if (absl::Status st = ReadHeaderLine(r, kSimplicesMagic, kSimplicesVersion,
                                       "diamesh-cubes");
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
  int64_t grid = 0;
  if (absl::Status st = ReadKeyLine(
          r, "grid", 1, MaxGridLevel(d),
          absl::StrCat("'grid K' with K in [1, ", MaxGridLevel(d), "] for dim ", d),
          "the 'dim' line", &grid);
      !st.ok()) {
    return st;
  }
  constexpr int64_t kMaxVertices = (int64_t{1} << 32) - 1;
  int64_t num_vertices = 0;
  if (absl::Status st = ReadKeyLine(
          r, "vertices", 0, kMaxVertices,
          absl::StrCat("'vertices V' with V in [0, ", kMaxVertices, "]"),
          "the 'grid' line", &num_vertices);
      !st.ok()) {
    return st;
  }
  SimplexMesh mesh;
  mesh.dim = d;
  mesh.grid = static_cast<int>(grid);
  const uint64_t top = uint64_t{1} << grid;
  std::string_view f[kMaxDim + 2];
  mesh.coords.reserve(std::min<uint64_t>(num_vertices * d, kMaxReserve));
  for (int64_t v = 0; v < num_vertices; ++v) {
    if (!r.Next()) {
      return r.EndOfInput(absl::StrCat("the input ends after ", v, " of the ",
                                       num_vertices,
                                       " vertex lines that 'vertices' announced "
                                       "(truncated file?)"));
    }
    const int n = SplitFields(r.line(), f, kMaxDim + 2);
    if (n >= 1 && f[0] == "simplices") {
      return r.Error(absl::StrCat("found 'simplices' after ", v, " of the ",
                                  num_vertices,
                                  " vertex lines that 'vertices' announced"));
    }
    if (n != d) {
      return r.Error(absl::StrCat("expected vertex ", v, " as '", Syntax("c_", 1, d),
                                  "' with ", d, " coordinates, got ", n, ": '",
                                  QuoteForMessage(r.line()), "'",
                                  TruncationHint(r, n, d)));
    }
    for (int k = 0; k < d; ++k) {
      uint64_t c = 0;
      if (ParseIntResult p = ParseUint64(f[k], &c); p != ParseIntResult::kOk) {
        return r.Error(DescribeBadInt(
            absl::StrCat("coordinate ", k + 1, " of vertex ", v), f[k], p, true));
      }
      if (c > top) {
        return r.Error(absl::StrCat("coordinate ", c, " on axis ", k + 1,
                                    " of vertex ", v, " is outside [0, 2^", grid,
                                    " = ", top, "]"));
      }
      mesh.coords.push_back(static_cast<uint32_t>(c));
    }
  }
  const int64_t before = r.line_number();
  const int64_t max_simplices = INT64_MAX / (d + 1);
  int64_t num_simplices = 0;
  if (absl::Status st = ReadKeyLine(
          r, "simplices", 0, max_simplices, "'simplices S' with S >= 0",
          absl::StrCat("the ", num_vertices, " vertex lines"), &num_simplices);
      !st.ok()) {
    if (r.line_number() != before && !r.failed() &&
        SplitFields(r.line(), f, kMaxDim + 2) == d) {
      uint64_t unused = 0;
      if (ParseUint64(f[0], &unused) != ParseIntResult::kOk) return st;
      return absl::InvalidArgumentError(absl::StrCat(
          st.message(), " (more vertex lines than the ", num_vertices,
          " that 'vertices' announced?)"));
    }
    return st;
  }
  mesh.simplices.reserve(std::min<uint64_t>(num_simplices * (d + 1), kMaxReserve));
  for (int64_t t = 0; t < num_simplices; ++t) {
    if (!r.Next()) {
      return r.EndOfInput(absl::StrCat("the input ends after ", t, " of the ",
                                       num_simplices,
                                       " simplex lines that 'simplices' announced "
                                       "(truncated file?)"));
    }
    const int n = SplitFields(r.line(), f, kMaxDim + 2);
    if (n != d + 1) {
      return r.Error(absl::StrCat("expected simplex ", t, " as '", Syntax("v_", 0, d),
                                  "' with ", d + 1, " vertex indices, got ", n,
                                  ": '", QuoteForMessage(r.line()), "'",
                                  TruncationHint(r, n, d + 1)));
    }
    for (int k = 0; k <= d; ++k) {
      uint64_t v = 0;
      if (ParseIntResult p = ParseUint64(f[k], &v); p != ParseIntResult::kOk) {
        return r.Error(DescribeBadInt(
            absl::StrCat("vertex index ", k + 1, " of simplex ", t), f[k], p, true));
      }
      if (v >= static_cast<uint64_t>(num_vertices)) {
        return r.Error(absl::StrCat("vertex index ", v, " of simplex ", t,
                                    " is out of range: there are ", num_vertices,
                                    " vertices (0-based indices)"));
      }
      mesh.simplices.push_back(static_cast<uint32_t>(v));
    }
  }
  if (r.Next()) {
    return r.Error(absl::StrCat("trailing garbage after the last of the ",
                                num_simplices, " simplices that 'simplices' announced: '",
                                QuoteForMessage(r.line()), "'"));
  }
  if (r.failed()) return r.EndOfInput("");
  return mesh;
}

void WriteSimplices(const SimplexMesh& mesh, std::ostream& os) {
  const int d = mesh.dim;
  ChunkWriter w(os);
  w.Append(kSimplicesMagic);
  w.AppendChar(' ');
  w.AppendUint(kSimplicesVersion);
  w.Append("\ndim ");
  w.AppendUint(static_cast<uint64_t>(d));
  w.Append("\ngrid ");
  w.AppendUint(static_cast<uint64_t>(mesh.grid));
  w.Append("\nvertices ");
  const size_t nv = mesh.num_vertices();
  w.AppendUint(nv);
  w.AppendChar('\n');
  const uint32_t* c = mesh.coords.data();
  for (size_t v = 0; v < nv; ++v, c += d) {
    w.AppendUint(c[0]);
    for (int k = 1; k < d; ++k) {
      w.AppendChar(' ');
      w.AppendUint(c[k]);
    }
    w.AppendChar('\n');
  }
  w.Append("simplices ");
  const size_t ns = mesh.num_simplices();
  w.AppendUint(ns);
  w.AppendChar('\n');
  const uint32_t* s = mesh.simplices.data();
  for (size_t t = 0; t < ns; ++t, s += d + 1) {
    w.AppendUint(s[0]);
    for (int k = 1; k <= d; ++k) {
      w.AppendChar(' ');
      w.AppendUint(s[k]);
    }
    w.AppendChar('\n');
  }
  w.Flush();
}

}  // namespace diamesh
