// Size and decoding speed of the diamond encoding against an explicit
// indexed mesh of the same triangulation, measured in the same run.
//
//   encoding_bench [--quick]
// For 2D, 3D and 4D bisection triangulations of sphere octrees (>= 10^6
// simplices each unless --quick) it prints, per simplex: bytes in memory
// and serialized (raw, zstd, lz4) for both forms and their ratio; and the
// decode throughput of whole meshes and of key ranges, with the time to
// expand the explicit mesh to the same vertex keys as the baseline.
#include <lz4.h>
#include <zstd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "bench/bench_util.h"
#include "core/bisection/triangulate.h"
#include "core/cubes/balance.h"
#include "core/cubes/cube_mesh_generators.h"
#include "core/encoding/diamond_encoding.h"
#include "core/encoding/diamond_file.h"
#include DIAMESH_BENCH_USAGE  // kUsage: this file's header comment

using namespace diamesh;

namespace {

double Seconds(std::chrono::steady_clock::time_point a) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
}

size_t Zstd(const std::string& s) {
  std::string out(ZSTD_compressBound(s.size()), '\0');
  return ZSTD_compress(out.data(), out.size(), s.data(), s.size(), 3);
}

size_t Lz4(const std::string& s) {
  std::string out(LZ4_compressBound(static_cast<int>(s.size())), '\0');
  return LZ4_compress_default(s.data(), out.data(), static_cast<int>(s.size()),
                              static_cast<int>(out.size()));
}

// The explicit indexed mesh as bytes: d+1 uint32 per simplex, then d
// uint32 per vertex.
std::string ExplicitBytes(const SimplexMesh& m) {
  std::string s(m.simplices.size() * 4 + m.coords.size() * 4, '\0');
  std::memcpy(s.data(), m.simplices.data(), m.simplices.size() * 4);
  std::memcpy(s.data() + m.simplices.size() * 4, m.coords.data(), m.coords.size() * 4);
  return s;
}

// The explicit mesh expanded to packed vertex keys: what decoding the
// diamonds produces, read from the explicit form instead.
void ExpandExplicit(const SimplexMesh& m, const std::vector<uint64_t>& vkeys,
                    std::vector<uint64_t>& out) {
  out.resize(m.simplices.size());
  for (size_t i = 0; i < m.simplices.size(); ++i) out[i] = vkeys[m.simplices[i]];
}

template <typename F>
double MinTime(int reps, F&& f) {
  double best = 1e30;
  for (int r = 0; r < reps; ++r) {
    const auto t = std::chrono::steady_clock::now();
    f();
    best = std::min(best, Seconds(t));
  }
  return best;
}

void Run(int d, int level, bool quick) {
  const CubeMesh cubes =
      Balance(*GenerateCubeMesh(d, GeneratorKind::kSphere, level), Connectivity::kEdge);
  TriangulateOptions opt;
  opt.validate = false;
  const SimplexMesh mesh = *Triangulate(cubes, opt);
  const DiamondRecords rec = *EncodeSimplices(mesh);
  const double S = static_cast<double>(mesh.num_simplices());
  std::printf("\n%dD sphere octree level %d: %zu cubes, %zu simplices, %zu vertices, %zu diamonds "
              "(%.2f simplices per diamond)\n",
              d, level, cubes.cubes.size(), mesh.num_simplices(), mesh.num_vertices(), rec.size(),
              S / rec.size());

  const std::string explicit_bytes = ExplicitBytes(mesh);
  const std::string diamond_bytes =
      SerializeDiamonds(DiamondFile{MeshFamily::kCubeTriangulation, rec});
  std::string diamond_memory(rec.bytes(), '\0');
  std::memcpy(diamond_memory.data(), rec.keys.data(), rec.keys.size() * 8);
  std::memcpy(diamond_memory.data() + rec.keys.size() * 8, rec.masks.data(), rec.masks.size());
  struct Row { const char* name; double diamond, expl; };
  const Row rows[] = {
      {"in memory", double(rec.bytes()), double(explicit_bytes.size())},
      {"serialized raw", double(diamond_bytes.size()), double(explicit_bytes.size())},
      {"serialized zstd-3", double(Zstd(diamond_bytes)), double(Zstd(explicit_bytes))},
      {"serialized lz4", double(Lz4(diamond_bytes)), double(Lz4(explicit_bytes))},
      {"in memory, zstd-3", double(Zstd(diamond_memory)), double(Zstd(explicit_bytes))},
  };
  std::printf("  %-20s %12s %12s %10s\n", "bytes per simplex", "diamonds", "explicit", "ratio");
  for (const Row& r : rows) {
    std::printf("  %-20s %12.3f %12.3f %9.2fx\n", r.name, r.diamond / S, r.expl / S, r.expl / r.diamond);
  }

  const int reps = quick ? 1 : 5;
  std::vector<uint64_t> vkeys(mesh.num_vertices());
  for (size_t v = 0; v < vkeys.size(); ++v) vkeys[v] = PackPoint(d, mesh.vertex(v));
  std::vector<uint64_t> out;
  const double t_explicit = MinTime(reps, [&] { ExpandExplicit(mesh, vkeys, out); });
  // Whole mesh into one buffer (already touched, as ExpandExplicit's is).
  const double t_decode = MinTime(reps, [&] {
    size_t next = 0;
    DecodeChunk(rec, next, rec.size(), out.data(), mesh.num_simplices());
  });
  // Streaming: chunks of 64K simplices into a reused buffer, as a server
  // sends them.
  std::vector<uint64_t> chunk(size_t{65536} * (d + 1));
  size_t streamed = 0;
  const double t_stream = MinTime(reps, [&] {
    streamed = 0;
    for (size_t next = 0; next < rec.size();) {
      streamed += DecodeChunk(rec, next, rec.size(), chunk.data(), 65536);
    }
  });
  // Key ranges: 200 random ranges of about 1% of the records each.
  std::mt19937_64 rng(5);
  std::vector<std::pair<size_t, size_t>> ranges;
  size_t range_simplices = 0;
  for (int i = 0; i < 200; ++i) {
    const size_t lo = rng() % rec.size();
    const size_t hi = std::min(rec.size(), lo + rec.size() / 100 + 1);
    const auto r = KeyRange(rec, rec.keys[lo], hi < rec.size() ? rec.keys[hi] : ~uint64_t{0});
    ranges.push_back(r);
    range_simplices += static_cast<size_t>(CountSimplices(rec, r.first, r.second));
  }
  const double t_ranges = MinTime(reps, [&] {
    for (const auto& [lo, hi] : ranges) {
      for (size_t next = lo; next < hi;) DecodeChunk(rec, next, hi, chunk.data(), 65536);
    }
  });
  std::printf("  decode whole mesh: %.1f M simplices/s; explicit expansion baseline: %.1f M/s "
              "(ratio %.2f)\n",
              S / t_decode / 1e6, S / t_explicit / 1e6, t_explicit / t_decode);
  std::printf("  decode streamed in 64K-simplex chunks: %.1f M simplices/s (%zu simplices)\n",
              streamed / t_stream / 1e6, streamed);
  std::printf("  decode 200 key ranges (%zu simplices): %.1f M simplices/s\n", range_simplices,
              range_simplices / t_ranges / 1e6);
  if (d == 3) {
    std::printf("  targets (3D): decode >= 50 M/s: %s; <= 2 bytes/simplex in memory: %s; "
                ">= 8x smaller raw and zstd and lz4: %s\n",
                S / t_decode / 1e6 >= 50 ? "PASS" : "FAIL", rec.bytes() / S <= 2 ? "PASS" : "FAIL",
                (rows[1].expl / rows[1].diamond >= 8 && rows[2].expl / rows[2].diamond >= 8 &&
                 rows[3].expl / rows[3].diamond >= 8)
                    ? "PASS"
                    : "FAIL");
  }
}

}  // namespace

int main(int argc, char** argv) {
  diamesh::bench::ExitOnHelp(argc, argv, kUsage);
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  Run(2, quick ? 8 : 15, quick);
  Run(3, quick ? 5 : 8, quick);
  Run(4, quick ? 3 : 5, quick);
  return 0;
}
