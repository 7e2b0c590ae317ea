#include "core/encoding/diamond_encoding.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>
#include <tuple>

#include "core/bisection/triangulate.h"
#include "core/cubes/balance.h"
#include "core/cubes/cube_mesh_generators.h"
#include "core/util/sort_prefix.h"
#include "core/validate/validate.h"

namespace diamesh {
namespace {

// A simplex as the sorted tuple of its vertices' packed keys.
using SimplexKey = std::array<uint64_t, kMaxDim + 1>;

std::vector<SimplexKey> SimplexSet(const SimplexMesh& m) {
  std::vector<SimplexKey> out;
  for (size_t t = 0; t < m.num_simplices(); ++t) {
    SimplexKey k{};
    for (int v = 0; v <= m.dim; ++v) k[v] = PackPoint(m.dim, m.vertex(m.simplex(t)[v]));
    SortPrefix(k, m.dim + 1);
    out.push_back(k);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<SimplexKey> SimplexSet(int d, const std::vector<uint64_t>& expanded) {
  std::vector<SimplexKey> out;
  for (size_t i = 0; i < expanded.size(); i += d + 1) {
    SimplexKey k{};
    std::copy(expanded.begin() + i, expanded.begin() + i + d + 1, k.begin());
    SortPrefix(k, d + 1);
    out.push_back(k);
  }
  std::sort(out.begin(), out.end());
  return out;
}

SimplexMesh TriangulateRandom(int d, int level, uint64_t seed) {
  CubeMesh cubes = Balance(*GenerateCubeMesh(d, GeneratorKind::kRandom, level, seed),
                           Connectivity::kEdge);
  return *Triangulate(cubes);
}

class EncodingDims : public ::testing::TestWithParam<int> {};

TEST_P(EncodingDims, TriangulationRoundTripIsExact) {
  const int d = GetParam();
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const SimplexMesh mesh = TriangulateRandom(d, d <= 3 ? 5 : (d == 4 ? 3 : 2), seed);
    absl::StatusOr<DiamondRecords> records = EncodeSimplices(mesh);
    ASSERT_TRUE(records.ok()) << records.status();
    ASSERT_TRUE(ValidateRecords(*records).ok()) << ValidateRecords(*records);
    EXPECT_EQ(static_cast<int64_t>(records->size()), CountDiamonds(mesh));
    std::vector<uint64_t> expanded;
    DecodeRecords(*records, 0, records->size(), expanded);
    EXPECT_EQ(SimplexSet(d, expanded), SimplexSet(mesh));
    const SimplexMesh decoded = DecodeToMesh(*records);
    EXPECT_TRUE(CheckConforming(decoded).ok());
    EXPECT_TRUE(CheckVolume(decoded).ok());
    EXPECT_EQ(decoded.num_vertices(), mesh.num_vertices());
  }
}

TEST_P(EncodingDims, KeyRangeDecodesExactlyThoseDiamonds) {
  const int d = GetParam();
  const SimplexMesh mesh = TriangulateRandom(d, d <= 3 ? 5 : (d == 4 ? 3 : 2), 7);
  const DiamondRecords records = *EncodeSimplices(mesh);
  std::mt19937_64 rng(42);
  for (int trial = 0; trial < 20; ++trial) {
    uint64_t a = records.keys[rng() % records.size()];
    uint64_t b = records.keys[rng() % records.size()];
    if (a > b) std::swap(a, b);
    const auto [lo, hi] = KeyRange(records, a, b);
    std::vector<uint64_t> part;
    DecodeRecords(records, lo, hi, part);
    // Reference: decode each record of the range alone and concatenate.
    std::vector<uint64_t> reference;
    for (size_t r = 0; r < records.size(); ++r) {
      if (records.keys[r] >= a && records.keys[r] < b) DecodeRecords(records, r, r + 1, reference);
    }
    EXPECT_EQ(SimplexSet(d, part), SimplexSet(d, reference));
    EXPECT_EQ(static_cast<int64_t>(part.size() / (d + 1)), CountSimplices(records, lo, hi));
  }
}

// Each decoded simplex carries the level and class Triangulate gave it: the
// decoder's level (grid - scale - 1) is the level of the cube it lies in.
TEST_P(EncodingDims, DecodedLabelsAreTriangulatesLabels) {
  const int d = GetParam();
  using Labelled = std::tuple<SimplexKey, int, int>;
  auto labelled = [](const SimplexMesh& m) {
    std::vector<Labelled> out;
    for (size_t t = 0; t < m.num_simplices(); ++t) {
      SimplexKey k{};
      for (int v = 0; v <= m.dim; ++v) k[v] = PackPoint(m.dim, m.vertex(m.simplex(t)[v]));
      SortPrefix(k, m.dim + 1);
      out.emplace_back(k, m.level[t], m.diamond_class[t]);
    }
    std::sort(out.begin(), out.end());
    return out;
  };
  for (GeneratorKind kind : {GeneratorKind::kRandom, GeneratorKind::kPoint}) {
    CubeMesh cubes = Balance(*GenerateCubeMesh(d, kind, d <= 3 ? 5 : (d == 4 ? 3 : 2), 11),
                             Connectivity::kEdge);
    const SimplexMesh mesh = *Triangulate(cubes);
    const SimplexMesh decoded = DecodeToMesh(*EncodeSimplices(mesh));
    ASSERT_EQ(decoded.level.size(), decoded.num_simplices());
    ASSERT_EQ(decoded.diamond_class.size(), decoded.num_simplices());
    const std::vector<Labelled> a = labelled(mesh), b = labelled(decoded);
    EXPECT_EQ(a, b);
    // Several levels, so that a wrong scale would show.
    EXPECT_GT(std::set<uint8_t>(mesh.level.begin(), mesh.level.end()).size(), 1u) << "d=" << d;
  }
}

INSTANTIATE_TEST_SUITE_P(D, EncodingDims, ::testing::Values(2, 3, 4, 5));

// IndexExpanded numbers the distinct points in key order, and every slot
// gets its own point back: repeats close together (the recent-key cache),
// far apart, and colliding in that cache (many keys) are all merged.
TEST(Encoding, IndexExpandedNumbersPointsInKeyOrder) {
  for (int d : {2, 3, 6}) {
    const int grid = std::min(6, MaxGridLevel(d));
    std::mt19937_64 rng(17 + d);
    std::vector<uint64_t> pool(20000);
    for (uint64_t& key : pool) {
      Point p{};
      for (int k = 0; k < d; ++k) p[k] = static_cast<uint32_t>(rng() % ((1u << grid) + 1));
      key = PackPoint(d, p);
    }
    std::vector<uint64_t> expanded;
    for (int i = 0; i < 300000; ++i) {
      const size_t back = std::min<size_t>(expanded.size(), rng() % 8);
      expanded.push_back(rng() % 3 == 0 || back == 0 ? pool[rng() % pool.size()]
                                                     : expanded[expanded.size() - back]);
    }
    expanded.resize(expanded.size() / (d + 1) * (d + 1));
    const SimplexMesh m = IndexExpanded(d, grid, expanded);
    std::vector<uint64_t> distinct = expanded;
    std::sort(distinct.begin(), distinct.end());
    distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
    ASSERT_EQ(m.num_vertices(), distinct.size()) << d;
    for (size_t v = 0; v < m.num_vertices(); ++v) {
      ASSERT_EQ(PackPoint(d, m.vertex(static_cast<uint32_t>(v))), distinct[v]) << d;
    }
    ASSERT_EQ(m.simplices.size(), expanded.size());
    for (size_t i = 0; i < expanded.size(); ++i) {
      ASSERT_EQ(PackPoint(d, m.vertex(m.simplices[i])), expanded[i]) << d << " slot " << i;
    }
  }
}

TEST(Encoding, MaskSizes) {
  EXPECT_EQ(MaskBits(2), 2);
  EXPECT_EQ(MaskBits(3), 8);
  EXPECT_EQ(MaskBits(4), 24);
  EXPECT_EQ(MaskBits(5), 64);
  EXPECT_EQ(MaskBits(6), 160);
}

TEST(Encoding, RejectsPartialDiamondParts) {
  SimplexMesh mesh = TriangulateRandom(3, 4, 1);
  // Drop one simplex: its part is no longer whole.
  mesh.simplices.resize(mesh.simplices.size() - 4);
  mesh.diamond_class.pop_back();
  EXPECT_FALSE(EncodeSimplices(mesh).ok());
}

// A simplex twice, or one whose class label is wrong, is refused.
TEST(Encoding, RejectsDuplicatesAndWrongClasses) {
  const SimplexMesh mesh = TriangulateRandom(3, 4, 1);
  SimplexMesh twice = mesh;
  twice.simplices.insert(twice.simplices.end(), mesh.simplices.begin(), mesh.simplices.begin() + 4);
  twice.diamond_class.push_back(mesh.diamond_class[0]);
  EXPECT_FALSE(EncodeSimplices(twice).ok());
  // The copy far from the original, past the cache.
  SimplexMesh far = mesh;
  far.simplices.insert(far.simplices.end(), mesh.simplices.end() - 4, mesh.simplices.end());
  far.diamond_class.push_back(mesh.diamond_class.back());
  far.simplices.insert(far.simplices.begin(), mesh.simplices.end() - 4, mesh.simplices.end());
  far.diamond_class.insert(far.diamond_class.begin(), mesh.diamond_class.back());
  EXPECT_FALSE(EncodeSimplices(far).ok());
  for (size_t t : {size_t{0}, mesh.num_simplices() / 2}) {
    SimplexMesh wrong = mesh;
    wrong.diamond_class[t] = static_cast<uint8_t>((wrong.diamond_class[t] + 1) % 3);
    EXPECT_FALSE(EncodeSimplices(wrong).ok()) << t;
  }
}

// The records do not depend on the simplices' order: shuffled, a diamond's
// parts arrive far apart and are merged from the cache's evictions.
TEST(Encoding, ShuffledSimplicesGiveTheSameRecords) {
  for (int d = 2; d <= 4; ++d) {
    const SimplexMesh mesh = TriangulateRandom(d, d == 4 ? 3 : 5, 2);
    absl::StatusOr<DiamondRecords> want = EncodeSimplices(mesh);
    ASSERT_TRUE(want.ok()) << want.status();
    std::vector<size_t> order(mesh.num_simplices());
    for (size_t t = 0; t < order.size(); ++t) order[t] = t;
    std::mt19937_64 rng(d);
    std::shuffle(order.begin(), order.end(), rng);
    SimplexMesh shuffled = mesh;
    for (size_t i = 0; i < order.size(); ++i) {
      std::copy_n(mesh.simplex(order[i]), d + 1, &shuffled.simplices[i * (d + 1)]);
      shuffled.diamond_class[i] = mesh.diamond_class[order[i]];
    }
    absl::StatusOr<DiamondRecords> got = EncodeSimplices(shuffled);
    ASSERT_TRUE(got.ok()) << got.status();
    EXPECT_EQ(got->keys, want->keys) << d;
    EXPECT_EQ(got->masks, want->masks) << d;
  }
}

}  // namespace
}  // namespace diamesh
