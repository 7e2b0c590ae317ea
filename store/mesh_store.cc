#include "store/mesh_store.h"

#include "rocksdb/cache.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "rocksdb/convenience.h"
#include "rocksdb/options.h"
#include "rocksdb/table.h"
#include "store/storage_keys.h"

namespace diamesh::server {

absl::Status FromRocks(const rocksdb::Status& st, const char* what) {
  if (st.ok()) return absl::OkStatus();
  const std::string msg = absl::StrCat("rocksdb ", what, ": ", st.ToString());
  if (st.IsCorruption()) return absl::DataLossError(msg);
  if (st.IsNotFound()) return absl::NotFoundError(msg);
  return absl::InternalError(msg);
}

RangeIterator::RangeIterator(rocksdb::DB* db, rocksdb::ColumnFamilyHandle* cf,
                             const rocksdb::Snapshot* snapshot, std::string lower,
                             std::string upper)
    : db_(db), cf_(cf), snapshot_(snapshot) {
  SetRange(std::move(lower), std::move(upper));
}

void RangeIterator::SetRange(std::string lower, std::string upper) {
  it_.reset();
  lower_ = std::move(lower);
  upper_ = std::move(upper);
  upper_slice_ = rocksdb::Slice(upper_);
  rocksdb::ReadOptions ro;
  ro.snapshot = snapshot_;
  ro.iterate_upper_bound = &upper_slice_;
  ro.fill_cache = true;
  it_.reset(db_->NewIterator(ro, cf_));
  it_->Seek(lower_);
}

absl::StatusOr<std::unique_ptr<MeshStore>> MeshStore::Open(const std::string& dir,
                                                           const Options& options) {
  std::unique_ptr<MeshStore> store(new MeshStore());
  rocksdb::CompressionType compression = rocksdb::kNoCompression;
  store->compression_ = "none";
  const std::vector<rocksdb::CompressionType> supported = rocksdb::GetSupportedCompressions();
  auto has = [&](rocksdb::CompressionType t) {
    return std::find(supported.begin(), supported.end(), t) != supported.end();
  };
  if (has(rocksdb::kZSTD)) {
    compression = rocksdb::kZSTD;
    store->compression_ = "zstd";
  } else if (has(rocksdb::kLZ4Compression)) {
    compression = rocksdb::kLZ4Compression;
    store->compression_ = "lz4";
  } else if (has(rocksdb::kSnappyCompression)) {
    compression = rocksdb::kSnappyCompression;
    store->compression_ = "snappy";
  }
  rocksdb::ColumnFamilyOptions cf_options;
  cf_options.compression = compression;
  cf_options.bottommost_compression = compression;
  rocksdb::BlockBasedTableOptions table;
  table.block_size = 16 * 1024;
  if (options.block_cache_bytes > 0) table.block_cache = rocksdb::NewLRUCache(options.block_cache_bytes);
  cf_options.table_factory.reset(rocksdb::NewBlockBasedTableFactory(table));

  rocksdb::DBOptions db_options;
  db_options.create_if_missing = true;
  db_options.create_missing_column_families = true;
  db_options.max_background_jobs = 2;

  std::vector<rocksdb::ColumnFamilyDescriptor> descriptors;
  descriptors.emplace_back(rocksdb::kDefaultColumnFamilyName, cf_options);
  auto with_dictionary = [&](uint32_t bytes) {
    rocksdb::ColumnFamilyOptions o = cf_options;
    if (bytes > 0 && compression == rocksdb::kZSTD) {
      o.compression_opts.max_dict_bytes = bytes;
      o.compression_opts.zstd_max_train_bytes = 100 * bytes;
    }
    return o;
  };
  for (const char* name : {kMeshesCf, kCubesCf, kDiamondsCf, kFieldsCf, kSimplicesCf}) {
    const std::string_view n(name);
    descriptors.emplace_back(name, n == kCubesCf      ? with_dictionary(options.cubes_dict_bytes)
                                   : n == kDiamondsCf ? with_dictionary(options.diamonds_dict_bytes)
                                                      : cf_options);
  }
  std::vector<rocksdb::ColumnFamilyHandle*> handles;
  rocksdb::Status st = rocksdb::DB::Open(db_options, dir, descriptors, &handles, &store->db_);
  if (!st.ok()) {
    return absl::InternalError(absl::StrCat("cannot open the database in ", dir, ": ", st.ToString()));
  }
  store->default_cf_ = handles[0];
  store->cfs_.assign(handles.begin() + 1, handles.end());
  return store;
}

MeshStore::~MeshStore() { Close().IgnoreError(); }

absl::Status MeshStore::Close() {
  if (db_ == nullptr) return absl::OkStatus();
  for (auto* h : cfs_) db_->DestroyColumnFamilyHandle(h);
  cfs_.clear();
  if (default_cf_) db_->DestroyColumnFamilyHandle(default_cf_);
  default_cf_ = nullptr;
  rocksdb::Status st = db_->Close();
  delete db_;
  db_ = nullptr;
  return FromRocks(st, "close");
}

absl::Status MeshStore::Write(rocksdb::WriteBatch* batch, bool sync) {
  rocksdb::WriteOptions wo;
  wo.sync = sync;
  return FromRocks(db_->Write(wo, batch), "write");
}

std::shared_ptr<const rocksdb::Snapshot> MeshStore::Snapshot() {
  rocksdb::DB* db = db_;
  return std::shared_ptr<const rocksdb::Snapshot>(
      db->GetSnapshot(), [db](const rocksdb::Snapshot* s) { db->ReleaseSnapshot(s); });
}

void MeshStore::DeleteMeshData(rocksdb::WriteBatch& batch, uint32_t id) const {
  const std::string lo = MeshPrefix(id), hi = MeshEnd(id);
  for (size_t i = 1; i < cfs_.size(); ++i) batch.DeleteRange(cfs_[i], lo, hi);
}

absl::StatusOr<MeshStore::RangeBytes> MeshStore::Bytes(rocksdb::ColumnFamilyHandle* cf,
                                                       uint32_t id) const {
  const std::string lo = MeshPrefix(id), hi = MeshEnd(id);
  const rocksdb::Range range(lo, hi);
  RangeBytes out;
  rocksdb::SizeApproximationOptions files_only;
  files_only.include_files = true;
  files_only.include_memtables = false;
  rocksdb::Status st = db_->GetApproximateSizes(files_only, cf, &range, 1, &out.sst);
  if (!st.ok()) return FromRocks(st, "approximate sizes");
  rocksdb::SizeApproximationOptions both;
  both.include_files = true;
  both.include_memtables = true;
  st = db_->GetApproximateSizes(both, cf, &range, 1, &out.total);
  if (!st.ok()) return FromRocks(st, "approximate sizes");
  uint64_t count = 0;
  db_->GetApproximateMemTableStats(cf, range, &count, &out.memtable);
  return out;
}

absl::Status MeshStore::Flush() {
  rocksdb::FlushOptions fo;
  fo.wait = true;
  return FromRocks(db_->Flush(fo, cfs_), "flush");
}

absl::Status MeshStore::CompactMesh(uint32_t id) {
  if (absl::Status st = Flush(); !st.ok()) return st;
  const std::string lo = MeshPrefix(id), hi = MeshEnd(id);
  const rocksdb::Slice lo_s(lo), hi_s(hi);
  rocksdb::CompactRangeOptions co;
  // Rewrite the last level too, so overwritten and deleted keys are gone.
  co.bottommost_level_compaction = rocksdb::BottommostLevelCompaction::kForce;
  for (size_t i = 1; i < cfs_.size(); ++i) {
    if (rocksdb::Status st = db_->CompactRange(co, cfs_[i], &lo_s, &hi_s); !st.ok()) {
      return FromRocks(st, "compact");
    }
  }
  return absl::OkStatus();
}

}  // namespace diamesh::server
