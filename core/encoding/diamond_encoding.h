// The O(d)-per-diamond encoding of a conforming RSB mesh (Weiss & De
// Floriani, Section 4.2): one record per diamond that owns at least one
// simplex of the mesh.
//
// A record is a key and a fixed-size presence mask.
//   key:  the Morton interleaving of the central vertex's coordinates on the
//         vertex grid (bit b of coordinate k at bit b*d + k; grid+1 bits per
//         axis, so d*(grid+1) <= 64). Records sorted by key are in Morton
//         order, so a box of space is a small number of key ranges.
//   mask: one bit per (parent, sector) pair of the diamond, MaskBytes(d)
//         bytes, bit b in byte b/8 at position b%8. Bit set = the
//         (d-i)! (i-1)! simplices of that pair are in the mesh.
//         class 0:   d bits; bit k = the (d-1)! Kuhn simplices whose path
//                    from the spine end c + 2^s tau steps first along axis k
//                    (they come from the parent on that axis).
//         class i>0: i 2^i bits. With the even axes e_0 < ... < e_{i-1}, the
//                    parent c +- 2^s e_r (side 1 = +) and the sector signs of
//                    the other even axes, in increasing axis order, as bits
//                    (1 = upper): bit = (2r + side) 2^(i-1) + signs.
// The granularity is per (parent, sector), so the mask represents exactly
// both diamond meshes Sigma_d (a diamond whole, clipped to the domain, or
// only the parts made by its refined parents) and the bisection
// triangulations Sigma_h of Algorithm 2, which refine a diamond inside one
// cube (one sector) at a time.
//   MaskBits(d) = max(d, (d-1) 2^(d-1)): 2, 8, 24, 64, 160 bits for d = 2..6.
#ifndef DIAMESH_CORE_ENCODING_DIAMOND_ENCODING_H_
#define DIAMESH_CORE_ENCODING_DIAMOND_ENCODING_H_

#include <cstdint>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "core/bisection/diamond.h"
#include "core/encoding/mask.h"
#include "core/grid/simplex_mesh.h"
#include "core/util/radix_sort.h"
#include "core/util/recent_keys.h"

namespace diamesh {

// The encoding in memory: records sorted by strictly increasing key.
struct DiamondRecords {
  int dim = 0;
  int grid = 0;
  std::vector<uint64_t> keys;
  std::vector<uint8_t> masks;  // MaskBytes(dim) per record

  size_t size() const { return keys.size(); }
  const uint8_t* mask(size_t r) const { return &masks[r * MaskBytes(dim)]; }
  // Bytes in memory: 8 per key plus the mask.
  size_t bytes() const { return keys.size() * 8 + masks.size(); }
};

uint64_t CentreKey(int d, const Point& centre);
Point CentreOfKey(int d, uint64_t key);

// Number of simplices a set mask bit stands for: (d-i)! (i-1)!, or (d-1)!
// for class 0.
int64_t SimplicesPerMaskBit(int d, int cls);

// The mask bit of simplex s (vertices in the order of diamond.h, the
// spine's two ends in either order) of the class-cls diamond centred at
// centre, or -1 if s is not one of its RSB simplices in that order.
int MaskBitOf(int d, int cls, const Point& centre, const SimplexPoints& s);

// [in] mesh: simplices in the vertex order of diamond.h, the spine's ends
// in either order (as Triangulate and the hierarchy produce them), with
// diamond_class. Returns the records, or
// INVALID_ARGUMENT if some simplex is not an RSB simplex of its diamond or
// the mesh holds only part of some (parent, sector) group.
absl::StatusOr<DiamondRecords> EncodeSimplices(const SimplexMesh& mesh);

// OK iff keys strictly increase, each is the centre of a diamond of the
// grid, and each mask is non-empty with bits only for pairs inside the
// domain. Decoding assumes this.
absl::Status ValidateRecords(const DiamondRecords& records);
// The cheap check of one record that decoding needs (the store runs it on
// every record it reads, the client library on every record it receives):
// the key is a diamond centre of the grid, the mask is not empty and has no
// bit past MaskBits(d). Whether each bit names a part inside the domain is
// ValidateRecords' question. INVALID_ARGUMENT naming the key otherwise.
absl::Status CheckRecordShape(int d, int grid, uint64_t centre_key, const uint8_t* mask);

// The number of simplices records [begin, end) decode to.
int64_t CountSimplices(const DiamondRecords& records, size_t begin, size_t end);

// What a decoder knows of each simplex besides its points, as the cell
// data of SimplexMesh: its diamond's class, and the level of the cubes that
// hold it (Diamond::cube_level(), grid - scale - 1), which is the level
// Triangulate gives the simplex.
struct SimplexLabels {
  std::vector<uint8_t> diamond_class;
  std::vector<uint8_t> level;
};

// [in] records valid; [out] expanded: appends d+1 packed points (PackPoint)
// per simplex of records [begin, end), in record order and in the vertex
// order of diamond.h; [out] labels (optional): appends each simplex's.
void DecodeRecords(const DiamondRecords& records, size_t begin, size_t end,
                   std::vector<uint64_t>& expanded, SimplexLabels* labels = nullptr);

// The most simplices one record decodes to.
int MaxSimplicesPerRecord(int d);

// Streaming decode: decodes whole records from next (advanced past them)
// while their simplices fit in capacity, writing d+1 packed points per
// simplex to out (and, where not null, the diamond class to classes and
// the cube level to levels: SimplexLabels). Returns the simplices written;
// at least one record is decoded when capacity >= MaxSimplicesPerRecord(d).
// [in] records valid, next <= end <= size().
size_t DecodeChunk(const DiamondRecords& records, size_t& next, size_t end, uint64_t* out,
                   size_t capacity, uint8_t* classes = nullptr, uint8_t* levels = nullptr);

// The records whose keys fall in [lo, hi): an index range.
std::pair<size_t, size_t> KeyRange(const DiamondRecords& records, uint64_t lo,
                                   uint64_t hi);

// An indexed mesh from expanded simplices: vertices deduplicated, in
// increasing order of their packed keys (PackPoint), like Triangulate's;
// the cell data are taken from labels when given. [in] expanded: fewer
// than 2^32 points and 2^31 distinct ones.
SimplexMesh IndexExpanded(int d, int grid, const std::vector<uint64_t>& expanded,
                          const SimplexLabels* labels = nullptr);

// IndexExpanded one point at a time, for streams (a client reading
// Extract's chunks), without holding every key: a point that repeats one
// seen shortly before is recorded as an alias of its first slot, the others
// as (key, slot) items; Finish sorts the items once. Add the points of each
// simplex in order, (d+1) per simplex.
class ExpandedIndexer {
 public:
  // [in] expected_points: a hint for the reserve; 0 if unknown.
  ExpandedIndexer(int d, int grid, size_t expected_points);
  void Add(uint64_t packed_point);
  size_t size() const { return ids_.size(); }
  // The mesh (no cell data). RESOURCE_EXHAUSTED at 2^32 points or 2^31
  // distinct ones.
  absl::StatusOr<SimplexMesh> Finish() &&;

 private:
  int d_, grid_;
  std::vector<uint32_t> ids_;  // per point: an alias, or filled by Finish
  std::vector<KeyValue> items_;
  RecentKeys<KeyValue> recent_;
};

// Decodes every record into an indexed mesh with level and diamond_class.
SimplexMesh DecodeToMesh(const DiamondRecords& records);

}  // namespace diamesh

#endif  // DIAMESH_CORE_ENCODING_DIAMOND_ENCODING_H_
