// Reading one mesh from the store at a snapshot: its cubes, diamond records
// and field (to rebuild the in-memory state at startup), and the expansion
// of records or explicit simplices into diamesh.v1.Simplices messages of a
// chosen size (Extract, and the removed/added simplices of Refine).
//
// Box queries: the box (integer, closed, on the mesh's vertex grid) is
// decomposed into aligned Morton blocks (MortonRangesForBox), each a key
// range of the mesh's explicit simplices, or (widened to whole pages) of
// its pages of diamond records; only those ranges are scanned, and each
// record's centre is then tested exactly.
#ifndef DIAMESH_STORE_MESH_READER_H_
#define DIAMESH_STORE_MESH_READER_H_

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "absl/container/btree_map.h"
#include "absl/status/status.h"
#include "core/encoding/diamond_encoding.h"
#include "core/field/scalar_field.h"
#include "core/grid/cube_mesh.h"
#include "diamesh/v1/mesh_service.pb.h"
#include "store/mesh_store.h"

namespace diamesh::server {

// The records of a mesh by centre key (core's Mask, encoding/mask.h).
using RecordMap = absl::btree_map<uint64_t, Mask>;

// Returns OK, or DEADLINE_EXCEEDED / CANCELLED when the caller should stop.
using InterruptCheck = std::function<absl::Status()>;

// A closed box of integer coordinates on a vertex grid.
struct GridBox {
  Point lo{}, hi{};
  bool Contains(int d, const Point& p) const {
    for (int k = 0; k < d; ++k) {
      if (p[k] < lo[k] || p[k] > hi[k]) return false;
    }
    return true;
  }
};

// The value of the field at a vertex of the mesh's grid. The field lives on
// the grid of level field_level (the mesh's N); a CUBES mesh's vertices are
// one level finer (grid = N + 1), and a vertex off the field's grid gets the
// multilinear interpolation of the field in its level-N cell (the average of
// the 2^m samples around it, m = its coordinates that are odd).
class FieldSampler {
 public:
  FieldSampler(const ScalarField* field, int field_level, int grid)
      : f_(field), field_level_(field_level), grid_(grid) {}
  // FieldAtGridPoint (field_interpolation.h) at a PackPoint of the grid.
  float At(uint64_t packed) const;

 private:
  const ScalarField* f_;
  int field_level_;
  int grid_;
};

// How a Simplices message carries vertices: coords (d uint32 each) or
// packed_vertices (the PackPoint values themselves).
enum class VertexForm { kCoords, kPacked };

// Appends n expanded simplices (d+1 packed points each) to out: coords (or
// packed_vertices), and values when sampler is not null.
void AppendSimplices(int d, const uint64_t* packed, size_t n, const FieldSampler* sampler,
                     diamesh::v1::Simplices* out, VertexForm form = VertexForm::kCoords);

// Where an extraction goes, in key order: blocks of diamond records (from
// the diamond store) or expanded simplices (from the explicit store).
class ExtractSink {
 public:
  virtual ~ExtractSink() = default;
  virtual absl::Status AddRecords(const DiamondRecords& block) = 0;
  // n simplices, d+1 packed points each.
  virtual absl::Status AddSimplices(const uint64_t* packed, size_t n) = 0;
  virtual absl::Status Finish() = 0;
  // The simplices added so far.
  virtual uint64_t total() const = 0;
};

// Cuts a stream of expanded simplices into messages of exactly `chunk`
// simplices (the last one shorter) and hands each to emit, which returns
// false when the receiver is gone (then Add/Finish return CANCELLED).
// Records are expanded with core's decoder, and their simplices carry
// levels and diamond_classes; a message that also holds simplices added as
// such carries neither.
class SimplexChunker : public ExtractSink {
 public:
  using Emit = std::function<bool(diamesh::v1::Simplices&)>;
  SimplexChunker(int d, int grid, size_t chunk, const FieldSampler* sampler, Emit emit)
      : SimplexChunker(d, grid, chunk, sampler, VertexForm::kCoords, std::move(emit)) {}
  SimplexChunker(int d, int grid, size_t chunk, const FieldSampler* sampler, VertexForm form,
                 Emit emit);
  absl::Status AddRecords(const DiamondRecords& block) override;
  absl::Status AddSimplices(const uint64_t* packed, size_t n) override;
  absl::Status Finish() override;
  uint64_t total() const override { return total_; }

 private:
  absl::Status Flush();
  // levels and classes: one per simplex, or both null.
  absl::Status Add(const uint64_t* packed, const uint8_t* levels, const uint8_t* classes,
                   size_t n);
  int d_;
  int grid_;
  size_t chunk_;
  const FieldSampler* sampler_;
  VertexForm form_;
  Emit emit_;
  diamesh::v1::Simplices msg_;
  size_t in_msg_ = 0;
  uint64_t total_ = 0;
  std::vector<uint64_t> decoded_;  // AddRecords' buffers
  std::vector<uint8_t> decoded_levels_, decoded_classes_;
  bool unlabelled_in_msg_ = false;
};

// Sends records as they are (VERTEX_ENCODING_DIAMONDS): messages of whole
// records standing for at most `chunk` simplices (one record at least) and
// at most max_bytes bytes. Simplices cannot be added (INTERNAL).
class DiamondChunker : public ExtractSink {
 public:
  using Emit = std::function<bool(diamesh::v1::DiamondRecordBlock&)>;
  DiamondChunker(int d, int grid, size_t chunk, size_t max_bytes, Emit emit);
  absl::Status AddRecords(const DiamondRecords& block) override;
  absl::Status AddSimplices(const uint64_t* packed, size_t n) override;
  absl::Status Finish() override;
  uint64_t total() const override { return total_; }

 private:
  absl::Status Flush();
  int d_;
  size_t chunk_;
  size_t max_bytes_;
  Emit emit_;
  diamesh::v1::DiamondRecordBlock msg_;
  uint64_t last_key_ = 0;
  uint64_t in_msg_ = 0;  // simplices in msg_
  uint64_t total_ = 0;
};

// --- loading (startup) ---
// The leaves of a CUBES mesh in Morton order, from its cube pages, or from
// the per-cube entries of a store written before them (storage_keys.h).
// DATA_LOSS on a malformed page or entry, or on both forms in one mesh.
absl::Status LoadCubes(const MeshStore& store, const rocksdb::Snapshot* snap, uint32_t id,
                       int d, int max_level, CubeMesh* cubes);
absl::Status LoadRecords(const MeshStore& store, const rocksdb::Snapshot* snap, uint32_t id,
                         int d, int grid, RecordMap* records);
// The records named by the keys of the mesh's explicit simplices (for
// EXPLICIT-only meshes); checks every value and the resulting masks.
absl::Status LoadRecordsFromExplicit(const MeshStore& store, const rocksdb::Snapshot* snap,
                                     uint32_t id, int d, int grid, RecordMap* records);
// The records of the page `page` (a DiamondPageOf value) as stored at snap
// (null: the latest), in key order; none when absent. DATA_LOSS on a
// malformed page.
absl::Status ReadRecordPage(const MeshStore& store, const rocksdb::Snapshot* snap, uint32_t id,
                            int d, int grid, uint64_t page, DiamondRecords* out);
// Records of the whole mesh, or of the centres in box when given.
absl::Status LoadRecordsInBox(const MeshStore& store, const rocksdb::Snapshot* snap,
                              uint32_t id, int d, int grid, const std::optional<GridBox>& box,
                              DiamondRecords* records);
// The field on the (2^N+1)^d grid. DATA_LOSS when chunks are missing or bad.
absl::Status LoadField(const MeshStore& store, const rocksdb::Snapshot* snap, uint32_t id,
                       int d, int N, ScalarField* field);

// --- extraction ---
// The simplices of the mesh's diamond records (the centres in box, if
// given), through the chunker. Checks interrupt between blocks of records.
absl::Status ExtractFromRecords(const MeshStore& store, const rocksdb::Snapshot* snap,
                                uint32_t id, int d, int grid,
                                const std::optional<GridBox>& box,
                                const InterruptCheck& interrupt, ExtractSink& out);
// The same from the explicit store.
absl::Status ExtractFromExplicit(const MeshStore& store, const rocksdb::Snapshot* snap,
                                 uint32_t id, int d, int grid,
                                 const std::optional<GridBox>& box,
                                 const InterruptCheck& interrupt, ExtractSink& out);
// DIAMONDS: the mesh of the upward closure of the refined diamonds whose
// DiamondError exceeds lod_error (the hierarchy rebuilt from the snapshot's
// records), restricted to the centres in box.
absl::Status ExtractLevelOfDetail(const MeshStore& store, const rocksdb::Snapshot* snap,
                                  uint32_t id, int d, int grid, const ScalarField& field,
                                  double lod_error, const std::optional<GridBox>& box,
                                  const InterruptCheck& interrupt, ExtractSink& out);

// Decodes the simplices of one diamond part (centre key, mask bit) on grid.
// [out] packed: d+1 points per simplex appended. Returns the simplex count.
size_t DecodePart(int d, int grid, uint64_t key, int bit, std::vector<uint64_t>& packed);

}  // namespace diamesh::server

#endif  // DIAMESH_STORE_MESH_READER_H_
