// diameshd's storage layer: key order (Morton ranges are key ranges), value
// checks (a corrupt value is DATA_LOSS), and the RocksDB wrapper.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <algorithm>
#include <filesystem>
#include <random>

#include "core/encoding/diamond_encoding.h"
#include "store/mesh_reader.h"
#include "store/mesh_store.h"
#include "store/storage_keys.h"

namespace diamesh::server {
namespace {

std::string TempDir() {
  std::string tmpl = (std::filesystem::temp_directory_path() / "diamesh_store_XXXXXX").string();
  char* made = mkdtemp(tmpl.data());
  EXPECT_NE(made, nullptr);
  return tmpl;
}

TEST(StorageKeys, BigEndianKeysSortLikeTheirFields) {
  std::mt19937_64 rng(7);
  for (int i = 0; i < 2000; ++i) {
    const uint32_t ida = rng() % 4, idb = rng() % 4;
    const uint64_t a = rng() >> (rng() % 64), b = rng() >> (rng() % 64);
    const bool less = std::make_pair(ida, a) < std::make_pair(idb, b);
    EXPECT_EQ(DiamondKey(ida, a) < DiamondKey(idb, b), less);
    EXPECT_EQ(SimplexKey(ida, a, 3, 1) < SimplexKey(idb, b, 3, 1), less);
    EXPECT_EQ(CubePageKey(ida, a) < CubePageKey(idb, b), less);
    EXPECT_EQ(LegacyCubeKey(ida, a, 2) < LegacyCubeKey(idb, b, 2), less);
    // Every key of a mesh lies in [MeshPrefix, MeshEnd).
    EXPECT_GE(DiamondKey(ida, a), MeshPrefix(ida));
    EXPECT_LT(DiamondKey(ida, a), MeshEnd(ida));
    EXPECT_LT(SimplexKey(ida, a, 255, 255), MeshEnd(ida));
  }
  EXPECT_EQ(DiamondKeyCentre(DiamondKey(5, 0x0123456789abcdefull).data()), 0x0123456789abcdefull);
  for (int d = 2; d <= 6; ++d) {
    for (int i = 0; i < 1000; ++i) {
      Point p{};
      for (int k = 0; k < d; ++k) p[k] = static_cast<uint32_t>(rng() & ((uint64_t{1} << PointKeyBits(d)) - 1));
      EXPECT_EQ(CentreOfKey(d, CentreKey(d, p)), p);
    }
  }
}

// The per-cube entries of stores written before the cube pages.
TEST(StorageKeys, LegacyCubeKeysAreInMortonOrder) {
  const int d = 3, N = 3;
  Cube parent{1, {1, 0, 1}};
  Cube child{2, {2, 1, 3}};  // inside parent
  Cube other{1, {0, 1, 1}};
  const std::string kp = LegacyCubeKey(1, AnchorKey(d, N, parent), parent.level);
  const std::string kc = LegacyCubeKey(1, AnchorKey(d, N, child), child.level);
  const std::string ko = LegacyCubeKey(1, AnchorKey(d, N, other), other.level);
  EXPECT_LT(kp, kc);  // depth-first: a cube before its descendants
  EXPECT_EQ(AnchorKey(d, N, other) < AnchorKey(d, N, parent), ko < kp);
  Cube back;
  ASSERT_TRUE(DecodeLegacyCubeKey(kc, d, N, &back).ok());
  EXPECT_EQ(back, child);
  EXPECT_EQ(DecodeLegacyCubeKey(LegacyCubeKey(1, 1, 0), d, N, &back).code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(DecodeLegacyCubeKey(LegacyCubeKey(1, 0, 9), d, N, &back).code(), absl::StatusCode::kDataLoss);
}

// Every point of the box has its CentreKey in one of the ranges; with a
// large budget the ranges hold no other point.
TEST(StorageKeys, MortonRangesCoverTheBox) {
  std::mt19937 rng(3);
  for (int d = 2; d <= 4; ++d) {
    const int side = d == 2 ? 24 : d == 3 ? 10 : 6;
    for (int trial = 0; trial < 12; ++trial) {
      Point lo{}, hi{};
      for (int k = 0; k < d; ++k) {
        lo[k] = rng() % side;
        hi[k] = lo[k] + rng() % (side - lo[k]);
      }
      for (size_t budget : {size_t{4}, size_t{100000}}) {
        const auto ranges = MortonRangesForBox(d, lo, hi, budget);
        ASSERT_FALSE(ranges.empty());
        for (size_t i = 1; i < ranges.size(); ++i) ASSERT_LT(ranges[i - 1].second, ranges[i].first);
        if (budget == 4) {
          EXPECT_LE(ranges.size(), 4u + (1u << d));
        }
        auto in_ranges = [&](uint64_t key) {
          auto it = std::upper_bound(ranges.begin(), ranges.end(), std::make_pair(key, UINT64_MAX));
          return it != ranges.begin() && std::prev(it)->first <= key && key <= std::prev(it)->second;
        };
        Point p{};
        int64_t total = 1;
        for (int k = 0; k < d; ++k) total *= side + 2;
        for (int64_t i = 0; i < total; ++i) {
          int64_t r = i;
          bool inside = true;
          for (int k = 0; k < d; ++k) {
            p[k] = static_cast<uint32_t>(r % (side + 2));
            r /= side + 2;
            inside = inside && p[k] >= lo[k] && p[k] <= hi[k];
          }
          const bool in = in_ranges(CentreKey(d, p));
          if (inside) {
            ASSERT_TRUE(in) << "d=" << d;
          }
          if (budget == 100000) {
            ASSERT_EQ(in, inside) << "d=" << d;
          }
        }
      }
    }
  }
  // An empty box has no range; the whole space is one range.
  Point lo{}, hi{};
  lo[0] = 3;
  hi[0] = 2;
  EXPECT_TRUE(MortonRangesForBox(2, lo, hi).empty());
  Point top{};
  top[0] = top[1] = UINT32_MAX;
  const auto all = MortonRangesForBox(2, Point{}, top);
  ASSERT_EQ(all.size(), 1u);
  EXPECT_EQ(all[0].first, 0u);
  EXPECT_EQ(all[0].second, UINT64_MAX);
}

TEST(StorageKeys, DiamondPagesAreChecked) {
  const int d = 3, grid = 4;
  // The root and two more centres of the grid, in key order, one page.
  std::vector<uint64_t> keys = {CentreKey(d, Point{8, 8, 8}), CentreKey(d, Point{8, 8, 12}),
                                CentreKey(d, Point{12, 12, 12})};
  std::sort(keys.begin(), keys.end());
  const uint64_t page = DiamondPageOf(d, keys[0]);
  ASSERT_EQ(DiamondPageOf(d, keys[2]), page);
  const uint8_t masks[3] = {0x07, 0x01, 0x3f};
  const std::string v = DiamondPageValue(d, keys.data(), masks, 3);
  std::vector<uint64_t> k;
  std::vector<uint8_t> m;
  ASSERT_TRUE(DecodeDiamondPage(d, grid, page, v, k, m).ok());
  EXPECT_EQ(k, keys);
  EXPECT_EQ(m, std::vector<uint8_t>(masks, masks + 3));
  auto code = [&](uint64_t at, const std::string& value) {
    std::vector<uint64_t> k2;
    std::vector<uint8_t> m2;
    return DecodeDiamondPage(d, grid, at, value, k2, m2).code();
  };
  const auto loss = absl::StatusCode::kDataLoss;
  std::string bad = v;
  bad[0] = 1;  // the format of single records, before pages
  EXPECT_EQ(code(page, bad), loss);
  EXPECT_EQ(code(page, v + "x"), loss);
  EXPECT_EQ(code(page, v.substr(0, v.size() - 1)), loss);
  EXPECT_EQ(code(page, v.substr(0, 1)), loss);
  EXPECT_EQ(code(page, ""), loss);
  EXPECT_EQ(code(page + 1, v), loss);  // not a page key
  // The records belong to another page.
  EXPECT_EQ(code(page + (uint64_t{1} << DiamondPageShift(d)), v), loss);
  bad = v;
  bad[1] = 0;  // no records
  EXPECT_EQ(code(page, bad), loss);
  const uint8_t zero[3] = {0x07, 0x00, 0x3f};
  EXPECT_EQ(code(page, DiamondPageValue(d, keys.data(), zero, 3)), loss);
  const std::vector<uint64_t> twice = {keys[0], keys[0]};
  EXPECT_EQ(code(page, DiamondPageValue(d, twice.data(), masks, 2)), loss);
  // Not a diamond centre: the origin is a corner of the domain.
  const uint64_t origin = CentreKey(d, Point{});
  EXPECT_EQ(code(DiamondPageOf(d, origin), DiamondPageValue(d, &origin, masks, 1)), loss);
  // d = 2 has 2 mask bits: bit 2 is impossible.
  const uint64_t c2 = CentreKey(2, Point{8, 8});
  const uint8_t wide[1] = {0x04};
  std::vector<uint64_t> k2;
  std::vector<uint8_t> m2;
  EXPECT_EQ(DecodeDiamondPage(2, grid, DiamondPageOf(2, c2), DiamondPageValue(2, &c2, wide, 1), k2, m2)
                .code(),
            loss);
}

TEST(StorageKeys, FieldAndSimplexValuesAreChecked) {
  std::vector<float> samples = {1.5f, -2.0f, 3.25f};
  const std::string v = FieldValue(samples.data(), samples.size());
  std::vector<float> out;
  ASSERT_TRUE(DecodeFieldValue(v, 3, out).ok());
  EXPECT_EQ(out, samples);
  std::string flipped = v;
  flipped[3] ^= 0x10;
  EXPECT_EQ(DecodeFieldValue(flipped, 3, out).code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(DecodeFieldValue(v, 4, out).code(), absl::StatusCode::kDataLoss);

  const uint64_t pts[4] = {1, 2, 3, 0xffffffffffull};
  const std::string s = SimplexValue(3, pts);
  uint64_t back[4];
  ASSERT_TRUE(DecodeSimplexValue(3, s, back).ok());
  EXPECT_EQ(back[3], pts[3]);
  EXPECT_EQ(DecodeSimplexValue(2, s, back).code(), absl::StatusCode::kDataLoss);
  std::string bad = s;
  bad[0] = 0;
  EXPECT_EQ(DecodeSimplexValue(3, bad, back).code(), absl::StatusCode::kDataLoss);

  diamesh::v1::Mesh m;
  m.set_name("m1");
  m.set_dim(3);
  uint32_t id = 0;
  diamesh::v1::Mesh back_mesh;
  ASSERT_TRUE(DecodeMeshValue("m1", EncodeMeshValue(42, m), &id, &back_mesh).ok());
  EXPECT_EQ(id, 42u);
  EXPECT_EQ(back_mesh.dim(), 3);
  EXPECT_EQ(DecodeMeshValue("m2", EncodeMeshValue(42, m), &id, &back_mesh).code(),
            absl::StatusCode::kDataLoss);
  EXPECT_EQ(DecodeMeshValue("m1", "\x01", &id, &back_mesh).code(), absl::StatusCode::kDataLoss);
}

TEST(MeshStore, WritesSnapshotsAndRanges) {
  const std::string dir = TempDir();
  {
    absl::StatusOr<std::unique_ptr<MeshStore>> store = MeshStore::Open(dir);
    ASSERT_TRUE(store.ok()) << store.status();
    MeshStore& s = **store;
    EXPECT_FALSE(s.compression().empty());
    rocksdb::WriteBatch batch;
    uint8_t mask[1] = {0x07};
    const int d = 3, grid = 4;
    const uint64_t root = CentreKey(d, Point{8, 8, 8});
    const std::string page = DiamondKey(1, DiamondPageOf(d, root));
    batch.Put(s.diamonds(), page, DiamondPageValue(d, &root, mask, 1));
    batch.Put(s.diamonds(), DiamondKey(2, DiamondPageOf(d, root)), DiamondPageValue(d, &root, mask, 1));
    ASSERT_TRUE(s.Write(&batch, true).ok());
    auto snap = s.Snapshot();
    rocksdb::WriteBatch del;
    s.DeleteMeshData(del, 1);
    ASSERT_TRUE(s.Write(&del, true).ok());
    RecordMap before, after, other;
    ASSERT_TRUE(LoadRecords(s, snap.get(), 1, d, grid, &before).ok());
    ASSERT_TRUE(LoadRecords(s, nullptr, 1, d, grid, &after).ok());
    ASSERT_TRUE(LoadRecords(s, nullptr, 2, d, grid, &other).ok());
    EXPECT_EQ(before.size(), 1u);
    EXPECT_EQ(after.size(), 0u);
    EXPECT_EQ(other.size(), 1u);
    // A corrupt value is DATA_LOSS for every reader.
    rocksdb::WriteBatch bad;
    bad.Put(s.diamonds(), DiamondKey(2, DiamondPageOf(d, root)), std::string("\x02\x01\x00\x00", 4));
    ASSERT_TRUE(s.Write(&bad, false).ok());
    EXPECT_EQ(LoadRecords(s, nullptr, 2, d, grid, &other).code(), absl::StatusCode::kDataLoss);
    SimplexChunker chunker(d, grid, 10, nullptr, [](diamesh::v1::Simplices&) { return true; });
    EXPECT_EQ(ExtractFromRecords(s, nullptr, 2, d, grid, std::nullopt, nullptr, chunker).code(),
              absl::StatusCode::kDataLoss);
    absl::StatusOr<MeshStore::RangeBytes> bytes = s.Bytes(s.diamonds(), 2);
    ASSERT_TRUE(bytes.ok());
    EXPECT_GT(bytes->total, 0u);
    snap.reset();
    EXPECT_TRUE(s.Close().ok());
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace diamesh::server
