#include "core/encoding/diamond_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <zlib.h>

#include "core/hierarchy/diamond_hierarchy.h"
#include "core/validate/validate.h"

namespace diamesh {
namespace {

using ::testing::HasSubstr;

DiamondFile SmallFile() {
  DiamondHierarchy h = *DiamondHierarchy::Create(2, 3);
  (void)h.Refine(Point{4, 4});
  (void)h.Refine(Point{2, 2});
  (void)h.Refine(Point{6, 4});
  return DiamondFile{MeshFamily::kDiamondMesh, h.Encode()};
}

TEST(DiamondFile, RoundTripWithSmallBlocks) {
  for (int d = 2; d <= 5; ++d) {
    DiamondHierarchy h = *DiamondHierarchy::Create(d, 3);
    Point c{};
    for (int k = 0; k < d; ++k) c[k] = 3;
    ASSERT_TRUE(h.Refine(c).ok());
    const DiamondFile f{MeshFamily::kDiamondMesh, h.Encode()};
    for (uint32_t block : {1u, 3u, 4096u}) {
      absl::StatusOr<DiamondFile> back = ParseDiamonds(SerializeDiamonds(f, block), "x.diamonds");
      ASSERT_TRUE(back.ok()) << back.status();
      EXPECT_EQ(back->records.keys, f.records.keys);
      EXPECT_EQ(back->records.masks, f.records.masks);
      EXPECT_EQ(back->family, f.family);
      EXPECT_EQ(back->records.dim, d);
    }
  }
}

TEST(DiamondFile, EveryTruncationIsRejected) {
  const std::string bytes = SerializeDiamonds(SmallFile(), 2);
  for (size_t len = 0; len < bytes.size(); ++len) {
    EXPECT_FALSE(ParseDiamonds(bytes.substr(0, len), "t.diamonds").ok()) << len;
  }
}

TEST(DiamondFile, EverySingleBitFlipIsDetectedOrDecodesToAValidMesh) {
  const std::string bytes = SerializeDiamonds(SmallFile(), 2);
  int detected = 0, valid = 0;
  for (size_t bit = 0; bit < bytes.size() * 8; ++bit) {
    std::string flipped = bytes;
    flipped[bit / 8] ^= static_cast<char>(1u << (bit % 8));
    absl::StatusOr<DiamondFile> f = ParseDiamonds(flipped, "f.diamonds");
    if (!f.ok()) {
      ++detected;
      continue;
    }
    const SimplexMesh m = DecodeToMesh(f->records);
    EXPECT_TRUE(CheckConforming(m).ok()) << "bit " << bit;
    EXPECT_TRUE(CheckVolume(m).ok()) << "bit " << bit;
    ++valid;
  }
  EXPECT_EQ(detected + valid, static_cast<int>(bytes.size() * 8));
  EXPECT_GT(detected, 0);
}

// The structural checks behind the checksum: flip a bit, then fix the
// checksum, so only the parser's own validation stands between the bytes
// and the decoder. Every outcome must be an error or valid records.
TEST(DiamondFile, StructuralChecksCatchFlipsBehindAFixedChecksum) {
  const std::string bytes = SerializeDiamonds(SmallFile(), 2);
  int rejected = 0;
  for (size_t bit = 0; bit < (bytes.size() - 4) * 8; ++bit) {
    std::string flipped = bytes.substr(0, bytes.size() - 4);
    flipped[bit / 8] ^= static_cast<char>(1u << (bit % 8));
    uLong crc = crc32(0L, Z_NULL, 0);
    crc = crc32(crc, reinterpret_cast<const Bytef*>(flipped.data()), static_cast<uInt>(flipped.size()));
    for (int i = 0; i < 4; ++i) flipped.push_back(static_cast<char>((crc >> (8 * i)) & 0xff));
    absl::StatusOr<DiamondFile> f = ParseDiamonds(flipped, "g.diamonds");
    if (!f.ok()) {
      ++rejected;
      continue;
    }
    EXPECT_TRUE(ValidateRecords(f->records).ok()) << "bit " << bit;
    std::vector<uint64_t> expanded;
    DecodeRecords(f->records, 0, f->records.size(), expanded);
    EXPECT_EQ(static_cast<int64_t>(expanded.size()),
              CountSimplices(f->records, 0, f->records.size()) * 3);
  }
  EXPECT_GT(rejected, 0);
}

TEST(DiamondFile, MessagesNameTheProblem) {
  const std::string bytes = SerializeDiamonds(SmallFile());
  EXPECT_THAT(ParseDiamonds("hello", "a.diamonds").status().message(),
              HasSubstr("a.diamonds: not a .diamonds file"));
  std::string corrupt = bytes;
  corrupt[40] ^= 1;
  EXPECT_THAT(ParseDiamonds(corrupt, "b.diamonds").status().message(), HasSubstr("checksum mismatch"));
  EXPECT_THAT(ParseDiamonds(bytes.substr(0, 20), "c.diamonds").status().message(), HasSubstr("truncated"));
}

}  // namespace
}  // namespace diamesh
