// The RocksDB database of diameshd: one DB under the data directory with the
// column families of storage_keys.h, all with the same options (so that the
// diamond and the explicit forms are measured alike), but for a dictionary:
//   - compression: zstd when this RocksDB build has it, else lz4, else
//     snappy, else none; the same for every level, bottommost included;
//     with zstd, the diamonds CF's SST files carry a trained dictionary of
//     16 KiB (Options);
//   - block-based tables with 16 KiB blocks, default cache;
//   - create_if_missing, create_missing_column_families.
// A commit is one WriteBatch (atomic, also across column families), written
// with WriteOptions.sync as asked: with sync the WAL is fsync'ed before
// Write returns, so an acknowledged change survives kill -9 and power loss;
// without it, it survives a process crash only.
#ifndef DIAMESH_STORE_MESH_STORE_H_
#define DIAMESH_STORE_MESH_STORE_H_

#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "rocksdb/db.h"
#include "rocksdb/write_batch.h"

namespace diamesh::server {

// RocksDB status to absl: Corruption -> DATA_LOSS, NotFound -> NOT_FOUND,
// anything else -> INTERNAL; the message names the operation.
absl::Status FromRocks(const rocksdb::Status& st, const char* what);

// An iterator over [lower, upper) of one CF at a snapshot (or the latest
// state when the snapshot is null). Owns its bounds.
class RangeIterator {
 public:
  RangeIterator(rocksdb::DB* db, rocksdb::ColumnFamilyHandle* cf,
                const rocksdb::Snapshot* snapshot, std::string lower, std::string upper);
  void Seek(const std::string& key) { it_->Seek(key); }
  void SeekToFirst() { it_->Seek(lower_); }
  bool Valid() const { return it_->Valid(); }
  void Next() { it_->Next(); }
  rocksdb::Slice key() const { return it_->key(); }
  rocksdb::Slice value() const { return it_->value(); }
  // OK, or the iterator's error (checked when Valid() turns false).
  absl::Status status() const { return FromRocks(it_->status(), "iterate"); }
  // Resets the upper bound (for a new range scan with the same iterator).
  void SetRange(std::string lower, std::string upper);

 private:
  rocksdb::DB* db_;
  rocksdb::ColumnFamilyHandle* cf_;
  const rocksdb::Snapshot* snapshot_;
  std::string lower_, upper_;
  rocksdb::Slice upper_slice_;
  std::unique_ptr<rocksdb::Iterator> it_;
};

class MeshStore {
 public:
  struct Options {
    // zstd dictionaries, one per SST file (RocksDB's CompressionOptions
    // max_dict_bytes, 0 = none, trained on 100 times as many sample bytes,
    // zstd_max_train_bytes), for the cubes and the diamonds CFs. The
    // defaults are what diameshd uses (cube_store_bench measured them).
    uint32_t cubes_dict_bytes = 0;
    uint32_t diamonds_dict_bytes = 16384;
    // The block cache, one LRU cache shared by every CF; 0 = RocksDB's
    // default (a cache per CF).
    size_t block_cache_bytes = 0;
  };
  // Opens (creating if needed) the DB under dir. INTERNAL with RocksDB's
  // message on failure (e.g. another process holds the directory's lock).
  static absl::StatusOr<std::unique_ptr<MeshStore>> Open(const std::string& dir,
                                                         const Options& options);
  static absl::StatusOr<std::unique_ptr<MeshStore>> Open(const std::string& dir) {
    return Open(dir, Options());
  }
  ~MeshStore();  // Close()
  MeshStore(const MeshStore&) = delete;
  MeshStore& operator=(const MeshStore&) = delete;

  // Flushes nothing (the WAL has everything), releases the handles and
  // closes the DB. Every snapshot must have been released.
  absl::Status Close();

  rocksdb::DB* db() const { return db_; }
  rocksdb::ColumnFamilyHandle* meshes() const { return cfs_[0]; }
  rocksdb::ColumnFamilyHandle* cubes() const { return cfs_[1]; }
  rocksdb::ColumnFamilyHandle* diamonds() const { return cfs_[2]; }
  rocksdb::ColumnFamilyHandle* fields() const { return cfs_[3]; }
  rocksdb::ColumnFamilyHandle* simplices() const { return cfs_[4]; }
  // "zstd", "lz4", "snappy" or "none": what every CF uses.
  const std::string& compression() const { return compression_; }

  absl::Status Write(rocksdb::WriteBatch* batch, bool sync);
  // A snapshot released when the last copy goes (must go before Close()).
  std::shared_ptr<const rocksdb::Snapshot> Snapshot();

  // Deletes every key of mesh id in the data CFs (not its descriptor).
  void DeleteMeshData(rocksdb::WriteBatch& batch, uint32_t id) const;

  // Bytes of mesh id's key range in cf.
  struct RangeBytes {
    uint64_t sst = 0;       // GetApproximateSizes, files only
    uint64_t memtable = 0;  // GetApproximateMemTableStats
    uint64_t total = 0;     // GetApproximateSizes, files and memtables
  };
  absl::StatusOr<RangeBytes> Bytes(rocksdb::ColumnFamilyHandle* cf, uint32_t id) const;

  // Flushes the memtables of every CF to SST files (for measurements).
  absl::Status Flush();
  // Flush(), then compacts mesh id's key range in every data CF: what is
  // left is its live data in compressed SST files (for measurements).
  absl::Status CompactMesh(uint32_t id);

 private:
  MeshStore() = default;
  rocksdb::DB* db_ = nullptr;
  std::vector<rocksdb::ColumnFamilyHandle*> cfs_;  // meshes, cubes, diamonds, fields, simplices
  rocksdb::ColumnFamilyHandle* default_cf_ = nullptr;
  std::string compression_;
};

}  // namespace diamesh::server

#endif  // DIAMESH_STORE_MESH_STORE_H_
