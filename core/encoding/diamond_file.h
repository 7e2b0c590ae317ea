// The .diamonds file: DiamondRecords serialized, through streams.
//
// Layout (little-endian):
//   offset  size  field
//   0       8     magic "DIAMONDS"
//   8       2     version (1)
//   10      1     dim d
//   11      1     grid level N (the vertex grid has (2^N + 1)^d points)
//   12      1     family: 0 = bisection triangulation of cubes (Sigma_h),
//                 1 = diamond mesh of a hierarchy (Sigma_d)
//   13      3     zero
//   16      8     record count R
//   24      4     records per block B (> 0)
//   28      4     block count ceil(R / B)
//   32      16/blk block index: first key (u64), byte offset of the block
//                 from the start of the block data (u64)
//   ...           blocks: the keys after the first as LEB128 deltas (> 0),
//                 then the block's masks, MaskBytes(d) each
//   end-4   4     CRC-32 (zlib) of every byte before it
// Keys and masks are those of diamond_encoding.h. Blocks let a reader
// decode a key range without parsing the whole file.
#ifndef DIAMESH_CORE_ENCODING_DIAMOND_FILE_H_
#define DIAMESH_CORE_ENCODING_DIAMOND_FILE_H_

#include <cstdint>
#include <istream>
#include <ostream>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "core/encoding/diamond_encoding.h"

namespace diamesh {

enum class MeshFamily : uint8_t { kCubeTriangulation = 0, kDiamondMesh = 1 };

struct DiamondFile {
  MeshFamily family = MeshFamily::kCubeTriangulation;
  DiamondRecords records;
};

// The serialized bytes. [in] records valid; block_records > 0.
std::string SerializeDiamonds(const DiamondFile& file, uint32_t block_records = 4096);
void WriteDiamonds(const DiamondFile& file, std::ostream& out);

// Parses and fully checks a serialized file: INVALID_ARGUMENT naming
// source and what is wrong (bad magic, version, dim, grid, truncation,
// checksum, malformed blocks, invalid records).
absl::StatusOr<DiamondFile> ParseDiamonds(std::string_view bytes, std::string_view source);
absl::StatusOr<DiamondFile> ReadDiamonds(std::istream& in, std::string_view source);

}  // namespace diamesh

#endif  // DIAMESH_CORE_ENCODING_DIAMOND_FILE_H_
