// Bytes of the cubes (and diamonds) column families after compaction, to
// choose the cube page format, its size and the compression.
//
//   cube_store_bench --sphere L [--dim D] [--p P] [--dict B]
//                    [--snapshot]
//     The edge-balanced sphere octree of level L (max_level N = L+1, as
//     service_bench and scripts/startup-bench.sh create it), written into
//     fresh stores: its cubes one entry per cube (the legacy form), as pages
//     of delta-coded varints (per leaf: the anchor key's step from the
//     previous one, in finest cells, and the level; a candidate, not a
//     stored format), and as the cube pages of store/cube_page.h, for page
//     sizes of p = 2..7 levels (or P only); and its diamond records in
//     their pages. Prints raw bytes, pages, and each CF's bytes after
//     compaction (MeshStore::Bytes, as Stats reports them), with a zstd
//     dictionary of B bytes for both CFs, trained on 100 B (0: none, the
//     default here; diameshd's own choice is MeshStore::Options()). --snapshot holds a
//     snapshot taken before the writes during the compaction, as a running
//     diameshd holds the snapshot of the mesh's first version: RocksDB then
//     keeps every entry's sequence number (8 bytes per key before
//     compression), where without it they are zeroed.
//   cube_store_bench --sphere L --splits K [--dim D]
//     K leaf splits of that mesh (the deepest of 8 random leaves, so mostly
//     in dense pages), each committed alone:
//     the time of PutCubeChanges (read, merge, encode the pages touched).
//   cube_store_bench --data DIR [--dict B] [--as-is]
//     A diameshd data directory (the server stopped), opened with that
//     dictionary: compacts each mesh (not with --as-is) and prints
//     its cubes and diamonds bytes. Compaction rewrites DIR's files: give it
//     a copy.
#include <stdlib.h>

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "bench/bench_util.h"
#include "core/bisection/triangulate.h"
#include "core/cubes/cube_tree.h"
#include "core/encoding/diamond_encoding.h"
#include "core/util/coding.h"
#include "store/cube_page.h"
#include "store/cube_writer.h"
#include "store/mesh_reader.h"
#include "store/mesh_store.h"
#include "store/storage_keys.h"
#include DIAMESH_BENCH_USAGE  // kUsage: this file's header comment

using namespace diamesh;
using namespace diamesh::server;

namespace {

std::string TempDir() {
  std::string tmpl = (std::filesystem::temp_directory_path() / "cube_store_bench_XXXXXX").string();
  if (mkdtemp(tmpl.data()) == nullptr) std::exit(2);
  return tmpl;
}

struct Entry {
  std::string key, value;
};

struct Run {
  MeshStore::Options options;
  bool snapshot = false;
};

// Writes the entries into a fresh store's CF (cubes or diamonds) as mesh 1,
// compacts, and returns the CF's bytes.
uint64_t StoredBytes(const Run& run, bool diamonds, const std::vector<Entry>& entries) {
  const std::string dir = TempDir();
  uint64_t bytes = 0;
  {
    std::unique_ptr<MeshStore> store = bench::ValueOrDie(MeshStore::Open(dir, run.options), "open");
    rocksdb::ColumnFamilyHandle* cf = diamonds ? store->diamonds() : store->cubes();
    std::shared_ptr<const rocksdb::Snapshot> before;
    if (run.snapshot) before = store->Snapshot();
    for (size_t i = 0; i < entries.size();) {
      rocksdb::WriteBatch batch;
      for (size_t n = 0; i < entries.size() && n < 100000; ++i, ++n) {
        batch.Put(cf, entries[i].key, entries[i].value);
      }
      bench::CheckOk(store->Write(&batch, false), "write");
    }
    bench::CheckOk(store->CompactMesh(1), "compact");
    bytes = bench::ValueOrDie(store->Bytes(cf, 1), "bytes").total;
    before.reset();
  }
  std::filesystem::remove_all(dir);
  return bytes;
}

uint64_t RawBytes(const std::vector<Entry>& entries) {
  uint64_t n = 0;
  for (const Entry& e : entries) n += e.key.size() + e.value.size();
  return n;
}

// The candidate format: per page, n, then per leaf the step of its anchor
// from the previous one (the first from the page key) in finest cells, and
// its level.
std::string VarintPage(int d, int N, uint64_t page, const std::vector<Cube>& cubes) {
  std::string s;
  s.push_back(4);
  PutVarint64(s, cubes.size());
  uint64_t prev = page;
  for (const Cube& c : cubes) {
    const uint64_t a = AnchorKey(d, N, c);
    PutVarint64(s, a - prev);
    prev = a;
    s.push_back(static_cast<char>(c.level));
  }
  return s;
}

void SphereSweep(int d, int level, int only_p, const Run& run) {
  const int N = level + 1;
  const CubeMesh mesh = bench::BalancedSphere(d, level);
  const CubeTree tree = bench::ValueOrDie(CubeTree::Create(mesh, N), "tree");
  const std::vector<Cube> leaves = tree.ToMesh().cubes;
  TriangulateOptions opt;
  opt.cell_data = true;
  opt.validate = false;
  opt.grid = N + 1;
  const SimplexMesh tri = bench::ValueOrDie(Triangulate(mesh, opt), "triangulate");
  const DiamondRecords rec = bench::ValueOrDie(EncodeSimplices(tri), "encode");
  const double S = double(tri.num_simplices());
  std::printf("sphere octree d=%d level %d, edge-balanced, max_level %d: %zu leaves, %zu simplices, "
              "%zu diamonds; zstd dictionary %u B (trained on %u B)%s\n",
              d, level, N, leaves.size(), tri.num_simplices(), rec.size(), run.options.cubes_dict_bytes,
              100 * run.options.cubes_dict_bytes, run.snapshot ? ", a snapshot held" : "");
  {
    std::vector<Entry> e;
    for (size_t i = 0; i < rec.size();) {
      const uint64_t page = DiamondPageOf(d, rec.keys[i]);
      size_t j = i;
      while (j < rec.size() && DiamondPageOf(d, rec.keys[j]) == page) ++j;
      e.push_back({DiamondKey(1, page), DiamondPageValue(d, &rec.keys[i], rec.mask(i), j - i)});
      i = j;
    }
    const uint64_t raw = RawBytes(e), stored = StoredBytes(run, true, e);
    std::printf("  diamond pages: %zu, raw %" PRIu64 " B, after compaction %" PRIu64
                " B (%.4f B/tet)\n", e.size(), raw, stored, stored / S);
  }
  {
    std::vector<Entry> e;
    e.reserve(leaves.size());
    for (const Cube& c : leaves) e.push_back({LegacyCubeKey(1, AnchorKey(d, N, c), c.level), LegacyCubeValue()});
    const uint64_t raw = RawBytes(e), stored = StoredBytes(run, false, e);
    std::printf("  cubes, per-cube entries (legacy): raw %" PRIu64 " B, after compaction %" PRIu64
                " B (%.3f B/leaf, %.4f B/tet)\n", raw, stored, double(stored) / leaves.size(), stored / S);
  }
  for (int p = 2; p <= std::min(N, 7); ++p) {
    if (only_p > 0 && p != only_p) continue;
    for (int form = 0; form < 2; ++form) {
      std::vector<Entry> e;
      std::vector<Cube> page_cubes;
      for (size_t i = 0; i < leaves.size(); ++i) {
        page_cubes.push_back(leaves[i]);
        const uint64_t page = CubePageOf(d, p, AnchorKey(d, N, leaves[i]));
        if (i + 1 < leaves.size() && CubePageOf(d, p, AnchorKey(d, N, leaves[i + 1])) == page) continue;
        e.push_back({CubePageKey(1, page),
                     form == 0 ? VarintPage(d, N, page, page_cubes)
                               : bench::ValueOrDie(EncodeCubePage(d, N, p, page, page_cubes), "encode")});
        page_cubes.clear();
      }
      const uint64_t raw = RawBytes(e), stored = StoredBytes(run, false, e);
      std::printf("  cubes, p=%d (%s): %zu pages, raw %" PRIu64 " B, after compaction %" PRIu64
                  " B (%.4f B/leaf, %.5f B/tet)\n",
                  p, form == 0 ? "delta varints" : "subtree bits", e.size(), raw, stored,
                  double(stored) / leaves.size(), stored / S);
    }
  }
}

// K random leaf splits of the sphere octree, each committed alone through
// PutCubeChanges (timed: reading, merging and encoding the touched pages,
// without the write).
void SplitLatency(int d, int level, int k) {
  const int N = level + 1;
  CubeTree tree = bench::ValueOrDie(CubeTree::Create(bench::BalancedSphere(d, level), N), "tree");
  const std::string dir = TempDir();
  {
    std::unique_ptr<MeshStore> store = bench::ValueOrDie(MeshStore::Open(dir), "open");
    rocksdb::WriteBatch batch;
    bench::CheckOk(PutCubes(*store, batch, 1, d, N, tree.ToMesh().cubes), "PutCubes");
    bench::CheckOk(store->Write(&batch, false), "write");
    bench::CheckOk(store->CompactMesh(1), "compact");  // the pages in SST files, as after Stats
    std::mt19937_64 rng(1);
    std::vector<Cube> leaves = tree.ToMesh().cubes;
    std::vector<double> ms;
    size_t changed = 0;
    for (int i = 0; i < k; ++i) {
      // The deepest of 8 random leaves: most pages touched are dense ones.
      Cube leaf = leaves[rng() % leaves.size()];
      for (int t = 0; t < 7; ++t) {
        const Cube& o = leaves[rng() % leaves.size()];
        if (o.level > leaf.level) leaf = o;
      }
      if (leaf.level == N || !tree.IsLeaf(leaf)) continue;
      absl::StatusOr<CubeTree::Change> ch = tree.Split(leaf);
      bench::CheckOk(ch.status(), "split");
      std::vector<CubeChange> changes;
      for (const Cube& c : ch->removed) changes.push_back({c, false});
      for (const Cube& c : ch->added) changes.push_back({c, true});
      changed += changes.size();
      batch.Clear();
      const auto t0 = bench::Clock::now();
      bench::CheckOk(PutCubeChanges(*store, batch, 1, d, N, changes), "PutCubeChanges");
      ms.push_back(1e3 * bench::SecondsSince(t0));
      bench::CheckOk(store->Write(&batch, false), "write");
    }
    std::sort(ms.begin(), ms.end());
    std::printf("sphere octree d=%d level %d: %zu splits (%zu changed leaves), PutCubeChanges p50 %.3f ms, "
                "p99 %.3f ms, max %.3f ms\n", d, level, ms.size(), changed, ms[ms.size() / 2],
                ms[ms.size() * 99 / 100], ms.back());
  }
  std::filesystem::remove_all(dir);
}

void DataDir(const std::string& dir, const Run& run, bool as_is) {
  std::unique_ptr<MeshStore> store = bench::ValueOrDie(MeshStore::Open(dir, run.options), "open");
  std::printf("%s: compression %s, dictionary %u B (trained on %u B)%s\n", dir.c_str(),
              store->compression().c_str(), run.options.cubes_dict_bytes,
              100 * run.options.cubes_dict_bytes,
              as_is ? ", as it is" : ", compacted");
  RangeIterator it(store->db(), store->meshes(), nullptr, "", std::string(1, '\xff'));
  for (; it.Valid(); it.Next()) {
    const std::string name = it.key().ToString();
    uint32_t id = 0;
    diamesh::v1::Mesh m;
    bench::CheckOk(DecodeMeshValue(name, std::string_view(it.value().data(), it.value().size()), &id, &m),
                   "descriptor");
    if (!as_is) bench::CheckOk(store->CompactMesh(id), "compact");
    const uint64_t cubes = bench::ValueOrDie(store->Bytes(store->cubes(), id), "bytes").total;
    const uint64_t diamonds = bench::ValueOrDie(store->Bytes(store->diamonds(), id), "bytes").total;
    const double S = double(m.counts().simplices());
    std::printf("  %s: %" PRIu64 " simplices, %" PRIu64 " cubes: cubes CF %" PRIu64
                " B (%.4f B/tet), diamonds CF %" PRIu64 " B (%.4f B/tet), both %" PRIu64
                " B (%.4f B/tet)\n",
                name.c_str(), m.counts().simplices(), m.counts().cubes(), cubes, cubes / S, diamonds,
                diamonds / S, cubes + diamonds, (cubes + diamonds) / S);
  }
  bench::CheckOk(it.status(), "iterate");
}

}  // namespace

int main(int argc, char** argv) {
  diamesh::bench::ExitOnHelp(argc, argv, kUsage);
  int sphere = -1, d = 3, only_p = 0, splits = 0;
  std::string data;
  Run run;
  bool as_is = false;
  uint32_t dict = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : "0";
    if (a == "--snapshot") run.snapshot = true;
    else if (a == "--as-is") as_is = true;
    else if (a == "--sphere") sphere = std::atoi(v), ++i;
    else if (a == "--dim") d = std::atoi(v), ++i;
    else if (a == "--splits") splits = std::atoi(v), ++i;
    else if (a == "--p") only_p = std::atoi(v), ++i;
    else if (a == "--data") data = v, ++i;
    else if (a == "--dict") dict = static_cast<uint32_t>(std::atol(v)), ++i;
    else {
      std::fprintf(stderr, "cube_store_bench: unknown argument '%s'\n", a.c_str());
      return 2;
    }
  }
  run.options.cubes_dict_bytes = dict;
  run.options.diamonds_dict_bytes = dict;
  if (sphere >= 0 && splits > 0) {
    SplitLatency(d, sphere, splits);
    return 0;
  }
  if (sphere >= 0) SphereSweep(d, sphere, only_p, run);
  if (!data.empty()) DataDir(data, run, as_is);
  if (sphere < 0 && data.empty()) {
    std::fprintf(stderr, "usage: cube_store_bench --sphere L [--dim D] [--p P] [--snapshot] | "
                         "--data DIR [--as-is]; [--dict B]\n");
    return 2;
  }
  return 0;
}
