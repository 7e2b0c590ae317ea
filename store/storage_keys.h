// The key and value formats of diameshd's RocksDB database: one DB, five
// column families. Every integer in a key is big-endian, so the byte order
// of keys is the numeric order of their fields; every integer in a value is
// little-endian. Every value starts with a format byte (kFormatV1 = 1, but
// kDiamondPageFormat = 2 for the pages of diamond records and
// kCubePageFormat = 3 for the pages of cubes); a reader that
// meets another format, a wrong size, a bad CRC or an impossible field
// reports DATA_LOSS.
//
//   CF "meshes"     key:   the mesh name (1..128 bytes of [A-Za-z0-9_.-])
//                   value: u8 format | u32 BE mesh id | serialized
//                          diamesh.v1.Mesh (the descriptor: kind, dim,
//                          max_level, storage, field spec, version, counts)
//   CF "cubes"      key:   u32 mesh id | u64 page: an AnchorKey(d, N, cube)
//                          with its low d * CubePageLevels(d, N) bits zero
//                   value: a cube page of cube_page.h, format 3
//                   (CUBES meshes only: the leaves of the nested mesh, in
//                   pages of the leaves anchored in one aligned Morton
//                   block. Stores written before the pages hold instead one
//                   entry per leaf, key u32 mesh id | u64 AnchorKey | u8
//                   level and value u8 format (1): LoadCubes still reads
//                   them, and the first change through PutCubeChanges
//                   rewrites the mesh's cubes as pages)
//   CF "diamonds"   key:   u32 mesh id | u64 page: a CentreKey with its low
//                          DiamondPageShift(d) bits zero
//                   value: u8 format (2) | LEB128 n >= 1 | n LEB128 steps:
//                          the first record's key minus the page, then each
//                          key minus the one before (> 0) | n masks of
//                          MaskBytes(d) bytes, in key order
//                   (the O(d)-per-diamond records of diamond_encoding.h,
//                   grouped in pages, one per aligned Morton block of
//                   2^DiamondPageShift(d) centre keys that holds a record:
//                   a Morton range of centres is a key range, and RocksDB's
//                   cost per entry, which would dwarf a record of a few
//                   bytes, is paid once per page. Every key is in its page
//                   and a diamond centre of the mesh's grid; no mask is
//                   empty or has a bit >= MaskBits(d))
//   CF "fields"     key:   u32 mesh id | u32 chunk index
//                   value: u8 format | n float32 LE samples | u32 LE CRC-32
//                          (zlib) of the format byte and the samples
//                   (the field on the (2^N+1)^d vertex grid, x fastest, in
//                   chunks of kFieldChunkSamples samples, the last shorter)
//   CF "simplices"  key:   u32 mesh id | u64 CentreKey | u8 mask bit |
//                          u8 ordinal of the simplex within that part
//                   value: u8 format | (d+1) u64 LE packed vertices
//                          (PackPoint on the mesh's grid, in the vertex order
//                          of diamond.h)
//                   (the explicit store, for EXPLICIT and BOTH meshes: one
//                   entry per simplex, keyed by the diamond part it belongs
//                   to, so the same box queries apply)
//
// A mesh's data in a CF is the key range [MeshPrefix(id), MeshPrefix(id+1)).
#ifndef DIAMESH_STORE_STORAGE_KEYS_H_
#define DIAMESH_STORE_STORAGE_KEYS_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/grid/hypercube.h"
#include "core/util/coding.h"
#include "diamesh/v1/mesh_service.pb.h"

namespace diamesh::server {

inline constexpr uint8_t kFormatV1 = 1;
inline constexpr int64_t kFieldChunkSamples = int64_t{1} << 16;

inline constexpr const char* kMeshesCf = "meshes";
inline constexpr const char* kCubesCf = "cubes";
inline constexpr const char* kDiamondsCf = "diamonds";
inline constexpr const char* kFieldsCf = "fields";
inline constexpr const char* kSimplicesCf = "simplices";

// [MeshPrefix(id), MeshEnd(id)) holds every key of mesh id in a data CF.
std::string MeshPrefix(uint32_t id);
std::string MeshEnd(uint32_t id);

// --- meshes ---
std::string EncodeMeshValue(uint32_t id, const diamesh::v1::Mesh& mesh);
// DATA_LOSS unless the value is a v1 record whose descriptor names `name`.
absl::Status DecodeMeshValue(std::string_view name, std::string_view value, uint32_t* id,
                             diamesh::v1::Mesh* mesh);

// --- cubes ---
// The key of a cube page (cube_page.h).
std::string CubePageKey(uint32_t id, uint64_t page);
inline constexpr size_t kCubePageKeySize = 12;
inline uint64_t CubePageKeyPage(const char* key) { return GetFixedBE<uint64_t>(key + 4); }
// The legacy form, one entry per leaf (read, never written by the server).
std::string LegacyCubeKey(uint32_t id, uint64_t anchor, int level);
inline constexpr size_t kLegacyCubeKeySize = 13;
// [in] key of kLegacyCubeKeySize bytes. Decodes the anchor and level;
// DATA_LOSS if the level exceeds max_level or the anchor is not aligned to it.
absl::Status DecodeLegacyCubeKey(std::string_view key, int d, int max_level, Cube* cube);
std::string LegacyCubeValue();
absl::Status CheckLegacyCubeValue(std::string_view value);

// --- diamonds ---
std::string DiamondKey(uint32_t id, uint64_t centre_key);
inline constexpr size_t kDiamondKeySize = 12;
inline uint64_t DiamondKeyCentre(const char* key) { return GetFixedBE<uint64_t>(key + 4); }
inline constexpr uint8_t kDiamondPageFormat = 2;
// 12 bits of key (4096 centres, 16^3 in 3D) or the nearest multiple of d.
inline constexpr int DiamondPageShift(int d) { return d * (12 / d > 0 ? 12 / d : 1); }
inline constexpr uint64_t DiamondPageOf(int d, uint64_t centre_key) {
  return centre_key & ~((uint64_t{1} << DiamondPageShift(d)) - 1);
}
// [in] n >= 1 records of one page, keys increasing, masks MaskBytes(d) each.
std::string DiamondPageValue(int d, const uint64_t* keys, const uint8_t* masks, size_t n);
// Checks a page (format, size, steps, each record as CheckDiamondMask
// does) and appends its records to keys and masks. DATA_LOSS naming the
// page otherwise; then keys and masks may have been appended to.
absl::Status DecodeDiamondPage(int d, int grid, uint64_t page, std::string_view value,
                               std::vector<uint64_t>& keys, std::vector<uint8_t>& masks);
// Checks a record of a mesh of dimension d on vertex grid `grid`: a valid
// centre, a non-empty mask with no bit past MaskBits(d). DATA_LOSS naming
// the key otherwise.
absl::Status CheckDiamondMask(int d, int grid, uint64_t centre_key, const uint8_t* mask);

// --- fields ---
std::string FieldKey(uint32_t id, uint32_t chunk);
std::string FieldValue(const float* samples, size_t n);
// [out] out: the samples appended. DATA_LOSS on a bad format, size or CRC,
// or a sample count other than expected.
absl::Status DecodeFieldValue(std::string_view value, size_t expected, std::vector<float>& out);
// Number of chunks of a field of `samples` samples.
inline uint32_t FieldChunks(int64_t samples) {
  return static_cast<uint32_t>((samples + kFieldChunkSamples - 1) / kFieldChunkSamples);
}

// --- simplices ---
std::string SimplexKey(uint32_t id, uint64_t centre_key, int bit, int ordinal);
inline constexpr size_t kSimplexKeySize = 14;
std::string SimplexValue(int d, const uint64_t* packed);
// [out] packed: d+1 vertices. DATA_LOSS on a bad format or size.
absl::Status DecodeSimplexValue(int d, std::string_view value, uint64_t* packed);

// --- box queries ---
// Key ranges [first, last] (inclusive, CentreKey values) that together hold
// every CentreKey of a point p with lo <= p <= hi (integer coordinates, d
// axes), from a decomposition of the box into aligned Morton blocks; at most
// about max_ranges ranges (blocks that straddle the box's boundary are kept
// whole once the budget is used, so callers still filter each key exactly).
// Sorted, disjoint, adjacent ones merged.
std::vector<std::pair<uint64_t, uint64_t>> MortonRangesForBox(int d, const Point& lo,
                                                              const Point& hi,
                                                              size_t max_ranges = 256);

}  // namespace diamesh::server

#endif  // DIAMESH_STORE_STORAGE_KEYS_H_
