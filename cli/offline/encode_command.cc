// diamesh encode --in M.cubes --out M.diamonds [--no-balance] [--json]
//
// Triangulates an (edge-balanced) .cubes mesh as triangulate does and
// writes its O(d)-per-diamond encoding as a .diamonds file (family: cube
// triangulation). Prints the sizes per simplex of the encoding (in memory,
// serialized) against an explicit indexed mesh (d+1 uint32 per simplex and
// d uint32 per vertex), raw and compressed with zstd (level 3) and lz4.
#include <algorithm>
#include <chrono>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/strings/str_cat.h"
#include "cli/commands.h"
#include "cli/file_io.h"
#include "cli/progress.h"
#include "cli/resource_limits.h"
#include "core/bisection/triangulate.h"
#include "core/encoding/diamond_encoding.h"
#include "core/encoding/diamond_file.h"
#include "fmt/core.h"
#include "lz4.h"
#include "zstd.h"

namespace diamesh::cli {
namespace {

constexpr int kZstdLevel = 3;

struct EncodeFlags {
  std::string in;
  std::string out;
  bool no_balance = false;
  uint64_t max_cells = 0;
  bool json = false;
};

// The zstd-compressed size of the concatenation of parts: one frame,
// streamed so that the parts are not copied.
absl::StatusOr<size_t> ZstdSize(const std::vector<std::string_view>& parts) {
  std::unique_ptr<ZSTD_CCtx, decltype(&ZSTD_freeCCtx)> cctx(ZSTD_createCCtx(),
                                                            &ZSTD_freeCCtx);
  if (!cctx) return absl::ResourceExhaustedError("zstd: cannot create a context");
  size_t total_in = 0;
  for (std::string_view p : parts) total_in += p.size();
  ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_compressionLevel, kZstdLevel);
  ZSTD_CCtx_setPledgedSrcSize(cctx.get(), total_in);
  std::vector<char> buf(ZSTD_CStreamOutSize());
  size_t total = 0;
  for (size_t i = 0; i < parts.size(); ++i) {
    const ZSTD_EndDirective mode = i + 1 == parts.size() ? ZSTD_e_end : ZSTD_e_continue;
    ZSTD_inBuffer in{parts[i].data(), parts[i].size(), 0};
    for (;;) {
      ZSTD_outBuffer out{buf.data(), buf.size(), 0};
      const size_t left = ZSTD_compressStream2(cctx.get(), &out, &in, mode);
      if (ZSTD_isError(left)) {
        return absl::InternalError(absl::StrCat("zstd: ", ZSTD_getErrorName(left)));
      }
      total += out.pos;
      if (mode == ZSTD_e_end ? left == 0 : in.pos == in.size) break;
    }
  }
  return total;
}

// The LZ4_compress_default size of the parts, in independent blocks of at
// most 64 MiB (LZ4's window is 64 KiB, so the split costs next to nothing).
absl::StatusOr<size_t> Lz4Size(const std::vector<std::string_view>& parts) {
  constexpr size_t kBlock = size_t{64} << 20;
  std::vector<char> buf;
  size_t total = 0;
  for (std::string_view p : parts) {
    for (size_t at = 0; at < p.size(); at += kBlock) {
      const int n = static_cast<int>(std::min(kBlock, p.size() - at));
      buf.resize(static_cast<size_t>(LZ4_compressBound(n)));
      const int c = LZ4_compress_default(p.data() + at, buf.data(), n,
                                         static_cast<int>(buf.size()));
      if (c <= 0) return absl::InternalError("lz4: compression failed");
      total += static_cast<size_t>(c);
    }
  }
  return total;
}

template <typename T>
std::string_view Bytes(const std::vector<T>& v) {
  return {reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T)};
}

int RunEncode(const EncodeFlags& o) {
  using Clock = std::chrono::steady_clock;
  std::vector<int64_t> lines;
  StageProgress progress("encode");
  progress.Stage(absl::StrCat("reading ", o.in));
  absl::StatusOr<CubeMesh> in = ReadCubesFile(o.in, o.no_balance ? &lines : nullptr);
  if (!in.ok()) return ReportError(in.status());
  const int d = in->dim;
  const size_t cubes_in = in->cubes.size();
  absl::StatusOr<std::unique_ptr<OutputFile>> out = OutputFile::Create(o.out);
  if (!out.ok()) return ReportError(out.status());

  if (absl::Status st = CheckTriangulationInputFits(*in, o.max_cells, o.in);
      !st.ok()) {
    return ReportError(st);
  }
  const Clock::time_point start = Clock::now();
  absl::StatusOr<CubeMesh> cubes = EdgeBalancedCubes(std::move(*in), lines, o.in, o.no_balance);
  if (!cubes.ok()) return ReportError(cubes.status());
  if (absl::Status st = CheckTriangulationFits(*cubes, o.max_cells, o.in); !st.ok()) {
    return ReportError(st);
  }
  TriangulateOptions topt;
  topt.validate = false;  // valid (ReadCubes) and edge-balanced
  progress.Stage("triangulating");
  absl::StatusOr<SimplexMesh> mesh = Triangulate(*cubes, topt);
  if (!mesh.ok()) return ReportError(mesh.status());
  const Clock::time_point triangulated = Clock::now();
  progress.Stage("encoding");
  absl::StatusOr<DiamondRecords> records = EncodeSimplices(*mesh);
  if (!records.ok()) return ReportError(records.status());
  DiamondFile file{MeshFamily::kCubeTriangulation, std::move(*records)};
  const std::string serialized = SerializeDiamonds(file);
  const Clock::time_point encoded = Clock::now();

  (*out)->stream().write(serialized.data(), static_cast<std::streamsize>(serialized.size()));
  if (absl::Status st = (*out)->Commit(); !st.ok()) return ReportError(st);
  progress.Stage("measuring compressed sizes");

  // The explicit indexed mesh: vertex coordinates then simplex indices.
  const std::vector<std::string_view> explicit_parts = {Bytes(mesh->coords),
                                                        Bytes(mesh->simplices)};
  const std::vector<std::string_view> encoding_parts = {serialized};
  absl::StatusOr<size_t> enc_zstd = ZstdSize(encoding_parts);
  absl::StatusOr<size_t> exp_zstd = ZstdSize(explicit_parts);
  absl::StatusOr<size_t> enc_lz4 = Lz4Size(encoding_parts);
  absl::StatusOr<size_t> exp_lz4 = Lz4Size(explicit_parts);
  for (const auto* st : {&enc_zstd, &exp_zstd, &enc_lz4, &exp_lz4}) {
    if (!st->ok()) return ReportError(st->status());
  }

  const DiamondRecords& r = file.records;
  const size_t ns = mesh->num_simplices();
  const size_t explicit_bytes = explicit_parts[0].size() + explicit_parts[1].size();
  struct Row {
    const char* key;    // JSON key
    const char* label;  // text label
    size_t encoding;
    size_t explicit_mesh;
  };
  const Row rows[] = {
      {"memory", "in memory", r.bytes(), explicit_bytes},
      {"file", "serialized", serialized.size(), explicit_bytes},
      {"zstd", "zstd -3", *enc_zstd, *exp_zstd},
      {"lz4", "lz4", *enc_lz4, *exp_lz4},
  };
  const double per_diamond = static_cast<double>(ns) / static_cast<double>(r.size());
  auto per_simplex = [&](size_t bytes) { return static_cast<double>(bytes) / ns; };
  auto ratio = [](const Row& row) {
    return static_cast<double>(row.explicit_mesh) / static_cast<double>(row.encoding);
  };
  const double seconds = std::chrono::duration<double>(encoded - start).count();

  progress.Done();
  if (o.json) {
    std::string sizes;
    for (const Row& row : rows) {
      absl::StrAppend(
          &sizes,
          fmt::format(", \"encoding_{0}_bytes\": {1}, \"encoding_{0}_per_simplex\": {2:.4f}, "
                      "\"explicit_{0}_bytes\": {3}, \"explicit_{0}_per_simplex\": {4:.4f}, "
                      "\"ratio_{0}\": {5:.3f}",
                      row.key, row.encoding, per_simplex(row.encoding), row.explicit_mesh,
                      per_simplex(row.explicit_mesh), ratio(row)));
    }
    fmt::print(
        StatusOut(), "{{\"dim\": {}, \"grid\": {}, \"cubes_in\": {}, \"cubes\": {}, \"vertices\": {}, "
        "\"simplices\": {}, \"diamonds\": {}, \"simplices_per_diamond\": {:.4f}{}, "
        "\"seconds\": {:.6f}}}\n",
        d, r.grid, cubes_in, cubes->cubes.size(), mesh->num_vertices(), ns, r.size(),
        per_diamond, sizes, seconds);
    return kExitOk;
  }
  fmt::print(StatusOut(), "dim:        {}\n", d);
  fmt::print(StatusOut(), "cubes in:   {}\n", cubes_in);
  fmt::print(StatusOut(), "cubes:      {}{}\n", cubes->cubes.size(),
             o.no_balance ? " (input already edge-balanced)" : " (after edge balancing)");
  fmt::print(StatusOut(), "vertices:   {}\n", mesh->num_vertices());
  fmt::print(StatusOut(), "simplices:  {}\n", ns);
  fmt::print(StatusOut(), "diamonds:   {} (records of {} bytes: 8 key + {} mask)\n", r.size(),
             8 + MaskBytes(d), MaskBytes(d));
  fmt::print(StatusOut(), "simplices per diamond: {:.3f}\n", per_diamond);
  fmt::print(StatusOut(), "bytes per simplex (total bytes). Explicit mesh: {} uint32 per simplex + {} "
             "per vertex, raw;\n  compressed: the .diamonds bytes against the raw explicit "
             "mesh.\n",
             d + 1, d);
  fmt::print(StatusOut(), "  {:<11} {:>24} {:>24} {:>18}\n", "", "encoding", "explicit mesh",
             "explicit/encoding");
  for (const Row& row : rows) {
    fmt::print(StatusOut(), "  {:<11} {:>24} {:>24} {:>17.2f}x\n", row.label,
               fmt::format("{:.3f} ({})", per_simplex(row.encoding), row.encoding),
               fmt::format("{:.3f} ({})", per_simplex(row.explicit_mesh), row.explicit_mesh),
               ratio(row));
  }
  fmt::print(StatusOut(), "time:       {:.3f} s (balance + triangulate {:.3f} s, encode {:.3f} s)\n",
             seconds, std::chrono::duration<double>(triangulated - start).count(),
             std::chrono::duration<double>(encoded - triangulated).count());
  fmt::print(StatusOut(), "wrote {}\n", o.out);
  return kExitOk;
}

}  // namespace

Command AddEncodeCommand(CLI::App& app) {
  auto o = std::make_shared<EncodeFlags>();
  CLI::App* sub = app.add_subcommand(
      "encode",
      "Triangulate a .cubes mesh and write its diamond encoding (.diamonds), with sizes");
  sub->add_option("--in", o->in, "input .cubes file")->required();
  sub->add_option("--out", o->out, "output .diamonds file")->required();
  sub->add_flag("--no-balance", o->no_balance,
                "do not balance: an input that is not edge-balanced is an error");
  sub->add_flag("--json", o->json, "print the figures as one JSON object");
  sub->add_option("--max-cells", o->max_cells,
                  MaxCellsHelp("simplices", SimplexBytes(3), "that is in 3D, as triangulate"));
  return {sub, [o] { return RunEncode(*o); }};
}

}  // namespace diamesh::cli
