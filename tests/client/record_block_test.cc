// ExpandRecords and ExpandRecordsInto: the same corners as core's decoder
// gives the whole mesh, and records that reach outside their grid refused
// with nothing appended.
#include "client/record_block.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "core/encoding/diamond_encoding.h"
#include "core/hierarchy/diamond_hierarchy.h"

namespace diamesh::client {
namespace {

DiamondRecords RandomMesh(int d, int grid, uint32_t seed) {
  DiamondHierarchy h = *DiamondHierarchy::Create(d, grid);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 40; ++i) {
    std::array<double, kMaxDim> x{};
    for (int k = 0; k < d; ++k) x[k] = u(rng);
    const Point c = h.LocateLeaf(x);
    if (Diamond::FromCentre(d, grid, c)->cube_level() < grid - 1) EXPECT_TRUE(h.Refine(c).ok());
  }
  return h.Encode();
}

TEST(RecordBlock, ExpandIntoGivesTheDecodersCorners) {
  for (int d = 2; d <= 5; ++d) {
    SCOPED_TRACE(d);
    const DiamondRecords rec = RandomMesh(d, d <= 3 ? 6 : 3, 17 + d);
    std::vector<uint64_t> whole(static_cast<size_t>(CountSimplices(rec, 0, rec.size())) * (d + 1));
    size_t next = 0;
    ASSERT_EQ(DecodeChunk(rec, next, rec.size(), whole.data(), whole.size() / (d + 1)) * (d + 1),
              whole.size());
    std::vector<uint64_t> chunks, buf;
    ASSERT_TRUE(ExpandRecords(rec, buf, [&](const uint64_t* p, size_t n) {
                  chunks.insert(chunks.end(), p, p + n * (d + 1));
                  return absl::OkStatus();
                }).ok());
    EXPECT_EQ(chunks, whole);
    std::vector<uint64_t> into = {1, 2, 3};
    ASSERT_TRUE(ExpandRecordsInto(rec, into).ok());
    ASSERT_EQ(into.size(), 3 + whole.size());
    EXPECT_TRUE(std::equal(whole.begin(), whole.end(), into.begin() + 3));
  }
}

TEST(RecordBlock, CornersOutsideTheDomainAreRefused) {
  // The class-1 diamond centred on the bottom edge of the square: one of its
  // two parts lies below y = 0. (DecodeRecordBlock refuses such a mask;
  // this is the check behind it.)
  DiamondRecords rec;
  rec.dim = 2;
  rec.grid = 3;
  rec.keys = {CentreKey(2, Point{4, 0})};
  rec.masks = {0x03};
  std::vector<uint64_t> into = {7, 8};
  EXPECT_EQ(ExpandRecordsInto(rec, into).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(into, (std::vector<uint64_t>{7, 8}));
  std::vector<uint64_t> buf;
  EXPECT_EQ(ExpandRecords(rec, buf, [](const uint64_t*, size_t) { return absl::OkStatus(); }).code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace diamesh::client
