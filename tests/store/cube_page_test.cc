// Cube pages (store/cube_page.h): random tilings round-trip at the finest
// level in d = 2, 3, 4; every malformed value is DATA_LOSS; every value
// that decodes is the encoding of what it decodes to.
#include "store/cube_page.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <string>
#include <vector>

namespace diamesh::server {
namespace {

// A random tiling of the cube (level, pos) whose leaves reach level N:
// a node splits while one of the targets (finest cells with a level) in it
// asks for a finer level.
struct Target {
  Point cell;
  int level;
};

void Tile(int d, int N, int level, const Point& pos, const std::vector<Target>& targets,
          std::vector<Cube>& out) {
  bool split = false;
  for (const Target& t : targets) {
    bool inside = true;
    for (int k = 0; k < d; ++k) inside = inside && (t.cell[k] >> (N - level)) == pos[k];
    split = split || (inside && t.level > level);
  }
  if (!split) {
    out.push_back(Cube{level, pos});
    return;
  }
  for (unsigned j = 0; j < (1u << d); ++j) {
    Point c{};
    for (int k = 0; k < d; ++k) c[k] = (pos[k] << 1) | ((j >> k) & 1u);
    Tile(d, N, level + 1, c, targets, out);
  }
}

// A random page of dimension d at the finest level N = MaxLevel(d): its key
// and leaves (a tiling of its root, or one larger leaf).
struct Page {
  uint64_t key;
  std::vector<Cube> cubes;
};

Page RandomPage(int d, std::mt19937_64& rng) {
  const int N = MaxLevel(d), p = CubePageLevels(d, N), root = N - p;
  Page page;
  const uint64_t code = rng() & ((uint64_t{1} << (d * root)) - 1);
  page.key = code << (d * p);
  if (rng() % 8 == 0) {  // one leaf larger than the page, anchored at its key
    const int r = static_cast<int>(rng() % root);
    const uint64_t c = rng() & ((uint64_t{1} << (d * r)) - 1);
    page.key = c << (d * (N - r));
    page.cubes.push_back(Cube{r, MortonDecode(d, r, c)});
    return page;
  }
  const Point pos = MortonDecode(d, root, code);
  std::vector<Target> targets(1 + rng() % 6);
  for (Target& t : targets) {
    for (int k = 0; k < d; ++k) {
      t.cell[k] = (pos[k] << p) | static_cast<uint32_t>(rng() & ((uint64_t{1} << p) - 1));
    }
    t.level = root + static_cast<int>(rng() % (p + 1));
  }
  targets[0].level = N;  // at least one finest leaf
  Tile(d, N, root, pos, targets, page.cubes);
  return page;
}

TEST(CubePage, RandomPagesRoundTripAtTheFinestLevel) {
  for (int d = 2; d <= 4; ++d) {
    std::mt19937_64 rng(100 + d);
    const int N = MaxLevel(d), p = CubePageLevels(d, N);
    for (int i = 0; i < 300; ++i) {
      const Page page = RandomPage(d, rng);
      absl::StatusOr<std::string> v = EncodeCubePage(d, N, p, page.key, page.cubes);
      ASSERT_TRUE(v.ok()) << v.status();
      std::vector<Cube> back{Cube{}};  // decoding appends
      ASSERT_TRUE(DecodeCubePage(d, N, p, page.key, *v, back).ok());
      back.erase(back.begin());
      ASSERT_EQ(back, page.cubes) << "d=" << d << " page " << page.key;
      // About 2^d / (2^d - 1) bits per leaf, plus two bytes.
      EXPECT_LE(v->size(), 2 + (page.cubes.size() * (1u << d) / ((1u << d) - 1) + 7) / 8 + 1);
    }
  }
}

TEST(CubePage, WholeMeshesAndSmallGrids) {
  // Small N: pages of few levels, or the whole mesh in one (N <= p).
  for (int d = 2; d <= 6; ++d) {
    std::mt19937_64 rng(7 * d);
    for (int N = 1; N <= 3; ++N) {
      const int p = CubePageLevels(d, N);
      EXPECT_EQ(p, std::min(N, std::max(1, 15 / d)));
      std::vector<Cube> cubes;
      std::vector<Target> targets(2);
      for (Target& t : targets) {
        for (int k = 0; k < d; ++k) t.cell[k] = static_cast<uint32_t>(rng() % (1u << N));
        t.level = static_cast<int>(rng() % (N + 1));
      }
      Tile(d, N, N - p, Point{}, targets, cubes);
      absl::StatusOr<std::string> v = EncodeCubePage(d, N, p, 0, cubes);
      ASSERT_TRUE(v.ok()) << v.status();
      std::vector<Cube> back;
      ASSERT_TRUE(DecodeCubePage(d, N, p, 0, *v, back).ok());
      EXPECT_EQ(back, cubes);
    }
  }
  // The root cube alone: format, level 0, one 0 bit.
  absl::StatusOr<std::string> root = EncodeCubePage(3, 4, 4, 0, std::vector<Cube>{Cube{}});
  ASSERT_TRUE(root.ok());
  EXPECT_EQ(*root, std::string("\x03\x00\x00", 3));
}

TEST(CubePage, EncodeRefusesWhatIsNoPage) {
  const int d = 2, N = 4, p = 2;  // pages of 4x4 finest cells, roots of level 2
  auto enc = [&](uint64_t page, std::vector<Cube> cubes) {
    return EncodeCubePage(d, N, p, page, cubes).status().code();
  };
  const auto kBad = absl::StatusCode::kInvalidArgument;
  EXPECT_EQ(enc(0, {}), kBad);                                   // no leaves
  EXPECT_EQ(enc(1, {Cube{4, {1, 0}}}), kBad);                    // key off the page grid
  EXPECT_EQ(enc(0, {Cube{3, {0, 0}}}), kBad);                    // a gap
  EXPECT_EQ(enc(0, {Cube{2, {0, 0}}, Cube{3, {1, 1}}}), kBad);   // overlap / outside
  EXPECT_EQ(enc(0, {Cube{1, {0, 0}}, Cube{2, {1, 0}}}), kBad);   // big leaf not alone
  EXPECT_EQ(enc(16, {Cube{1, {0, 1}}}), kBad);                   // big leaf not at the key
  EXPECT_EQ(enc(0, {Cube{5, {0, 0}}}), kBad);                    // level past N
  EXPECT_EQ(enc(0, {Cube{2, {4, 0}}}), kBad);                    // off its level's grid
  EXPECT_EQ(EncodeCubePage(d, N, 5, 0, std::vector<Cube>{Cube{}}).status().code(), kBad);
  std::vector<Cube> four;
  for (uint32_t j = 0; j < 4; ++j) four.push_back(Cube{3, {j & 1, j >> 1}});
  EXPECT_TRUE(EncodeCubePage(d, N, p, 0, four).ok());  // the level-2 root split once
  std::vector<Cube> sixteen;
  for (uint32_t j = 0; j < 16; ++j) {
    sixteen.push_back(Cube{4, MortonDecode(2, 4, j)});
  }
  EXPECT_TRUE(EncodeCubePage(d, N, p, 0, sixteen).ok());
}

TEST(CubePage, MalformedPagesAreDataLoss) {
  const int d = 3, N = 8, p = CubePageLevels(d, N), root = N - p;
  std::vector<Cube> tiling;
  Tile(d, N, root, Point{}, {{Point{3, 5, 1}, N}, {Point{30, 2, 17}, N - 1}}, tiling);
  const std::string good = *EncodeCubePage(d, N, p, 0, tiling);
  ASSERT_GT(good.size(), 4u);
  std::vector<Cube> out;
  ASSERT_TRUE(DecodeCubePage(d, N, p, 0, good, out).ok());
  auto loss = [&](uint64_t page, const std::string& v) {
    std::vector<Cube> o;
    return DecodeCubePage(d, N, p, page, v, o).code() == absl::StatusCode::kDataLoss;
  };
  EXPECT_TRUE(loss(0, ""));
  EXPECT_TRUE(loss(0, "\x03"));
  EXPECT_TRUE(loss(0, std::string("\x02") + good.substr(1)));           // another format
  EXPECT_TRUE(loss(0, std::string("\x03\x04", 2) + good.substr(2)));    // root level past N - p
  EXPECT_TRUE(loss(0, good.substr(0, good.size() - 1)));                // bits missing
  EXPECT_TRUE(loss(0, good + std::string(1, '\0')));                    // a byte left over
  EXPECT_TRUE(loss(0, std::string("\x03\x00\x00", 3)));                 // bytes after one leaf
  EXPECT_TRUE(loss(uint64_t{1} << (d * p), std::string("\x03\x02", 2)));  // leaf not aligned
  EXPECT_TRUE(loss(1, good));                                           // key off the page grid
  EXPECT_TRUE(loss(uint64_t{1} << (d * N), std::string("\x03\x00", 2)));  // key past the grid
  EXPECT_TRUE(loss(0, std::string("\x03\x03\x01", 3)));                 // a split, children missing
  // Unused bits of the last byte set.
  const std::string one_leaf = *EncodeCubePage(d, N, p, 0, std::vector<Cube>{Cube{root, {}}});
  ASSERT_EQ(one_leaf, std::string("\x03\x03\x00", 3));
  EXPECT_TRUE(loss(0, std::string("\x03\x03\x02", 3)));
  // A valid single leaf larger than the page.
  std::vector<Cube> o;
  ASSERT_TRUE(DecodeCubePage(d, N, p, 0, std::string("\x03\x01", 2), o).ok());
  EXPECT_EQ(o, (std::vector<Cube>{Cube{1, {}}}));
  // Geometry the store never uses.
  EXPECT_EQ(DecodeCubePage(d, N, 0, 0, good, o).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(DecodeCubePage(7, N, p, 0, good, o).code(), absl::StatusCode::kInvalidArgument);
}

// Random damage to valid pages: DATA_LOSS, or a value that is exactly the
// encoding of the leaves it decodes to; never a crash or a read past it.
TEST(CubePage, DamagedPagesDecodeCanonicallyOrFail) {
  for (int d = 2; d <= 4; ++d) {
    std::mt19937_64 rng(900 + d);
    const int N = MaxLevel(d), p = CubePageLevels(d, N);
    int lost = 0, kept = 0;
    for (int i = 0; i < 400; ++i) {
      const Page page = RandomPage(d, rng);
      std::string v = *EncodeCubePage(d, N, p, page.key, page.cubes);
      switch (rng() % 4) {
        case 0: v[rng() % v.size()] ^= static_cast<char>(1u << (rng() % 8)); break;
        case 1: v.resize(rng() % v.size()); break;
        case 2: v.insert(v.begin() + static_cast<long>(rng() % (v.size() + 1)), static_cast<char>(rng())); break;
        default:
          for (char& c : v) {
            if (rng() % 4 == 0) c = static_cast<char>(rng());
          }
      }
      std::vector<Cube> out;
      const absl::Status st = DecodeCubePage(d, N, p, page.key, v, out);
      if (!st.ok()) {
        EXPECT_EQ(st.code(), absl::StatusCode::kDataLoss) << st;
        ++lost;
        continue;
      }
      ++kept;
      EXPECT_LE(out.size(), uint64_t{1} << (d * p));
      absl::StatusOr<std::string> again = EncodeCubePage(d, N, p, page.key, out);
      ASSERT_TRUE(again.ok()) << again.status();
      EXPECT_EQ(*again, v);
    }
    EXPECT_GT(lost, 100) << d;
    std::printf("d=%d: %d damaged pages refused, %d decoded (canonically)\n", d, lost, kept);
  }
}

}  // namespace
}  // namespace diamesh::server
