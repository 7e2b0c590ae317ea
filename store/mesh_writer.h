// Writing one mesh's diamond records and explicit simplices into a
// WriteBatch, in the page format of storage_keys.h. The state layer hands
// over records and changes; only the store builds pages and keys.
//
// Pages: a diamond page holds the records whose centre keys share
// DiamondPageOf; a change rewrites every page it touches whole (its
// records merged with the changes, in key order), and deletes a page left
// with no record. Explicit simplices are one entry per simplex, keyed by
// (centre key, part bit, ordinal within the part), as DecodePart orders them.
#ifndef DIAMESH_STORE_MESH_WRITER_H_
#define DIAMESH_STORE_MESH_WRITER_H_

#include <cstdint>
#include <span>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "core/encoding/mask.h"
#include "rocksdb/write_batch.h"
#include "store/mesh_reader.h"
#include "store/mesh_store.h"

namespace diamesh::server {

// One record's change in a commit.
struct RecordChange {
  uint64_t key = 0;
  Mask old_mask{};
  Mask new_mask{};
  bool had = false;  // the record existed before
};

// Puts every page of records (a whole mesh; the mesh's old pages must be
// deleted in the same batch, or absent).
void PutRecordPages(const MeshStore& store, rocksdb::WriteBatch& batch, uint32_t id, int d,
                    const RecordMap& records);

// Rewrites the pages that changes touch. [in] old_pages: every page a
// change touches (DiamondPageOf its key) as it is before the change (empty
// if absent); changes: sorted by key, each key once.
using RecordPages = absl::flat_hash_map<uint64_t, DiamondRecords>;
void PutRecordPageChanges(const MeshStore& store, rocksdb::WriteBatch& batch, uint32_t id, int d,
                          const RecordPages& old_pages, std::span<const RecordChange> changes);

// Puts the explicit simplices of every part present in records.
void PutExplicitSimplices(const MeshStore& store, rocksdb::WriteBatch& batch, uint32_t id, int d,
                          int grid, const RecordMap& records);

// The expanded simplices of a change's parts, in key order and bit order
// within a key: removed (old and not new) and added (new and not old).
struct ExpandedChange {
  struct Part {
    uint64_t key;
    int bit;
    size_t first, count;  // simplices of the part in removed or added
  };
  std::vector<Part> removed_parts, added_parts;
  std::vector<uint64_t> removed, added;  // d+1 packed points per simplex
};
ExpandedChange ExpandChanges(int d, int grid, std::span<const RecordChange> changes);

// Deletes the removed parts' explicit simplices and puts the added ones.
void PutExplicitChanges(const MeshStore& store, rocksdb::WriteBatch& batch, uint32_t id, int d,
                        const ExpandedChange& change);

}  // namespace diamesh::server

#endif  // DIAMESH_STORE_MESH_WRITER_H_
