// Writing a CUBES mesh's leaves as cube pages (cube_page.h) into a commit's
// WriteBatch: the whole mesh, or only the pages a change touches. The state
// layer hands over leaves; the pages are built here.
//
// Contract: after the batch is written, the mesh's cubes CF holds exactly
// the pages of the leaves given (PutCubes, into a range the caller cleared)
// or of the stored leaves with the change applied (PutCubeChanges), one
// page per aligned block that holds an anchor, no empty page; either way
// what a full rewrite of the resulting leaves would write. Writes of one
// mesh are serialized by the caller.
#ifndef DIAMESH_STORE_CUBE_WRITER_H_
#define DIAMESH_STORE_CUBE_WRITER_H_

#include <cstdint>
#include <span>

#include "absl/status/status.h"
#include "core/grid/hypercube.h"
#include "rocksdb/write_batch.h"
#include "store/mesh_store.h"

namespace diamesh::server {

// A leaf that a change added or removed.
struct CubeChange {
  Cube cube;
  bool added = false;
};

// [in] cubes: the leaves of mesh id (dimension d, max_level N), which tile
// [0,1]^d, in Morton order. Puts their pages in batch (the caller deletes
// what was there). INVALID_ARGUMENT if they are out of order or no tiling.
absl::Status PutCubes(const MeshStore& store, rocksdb::WriteBatch& batch, uint32_t id, int d,
                      int N, std::span<const Cube> cubes);

// [in] changes: the net change of mesh id's leaves since its last write,
// each leaf at most once. Reads the pages it touches from the DB's latest
// state and puts them back changed in batch, deleting a page left empty.
// DATA_LOSS when a removed leaf is not stored or an added one already is,
// or a page does not decode. A mesh still in per-cube entries (storage_keys.h)
// is rewritten whole, as pages.
absl::Status PutCubeChanges(const MeshStore& store, rocksdb::WriteBatch& batch, uint32_t id,
                            int d, int N, std::span<const CubeChange> changes);

}  // namespace diamesh::server

#endif  // DIAMESH_STORE_CUBE_WRITER_H_
