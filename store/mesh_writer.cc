#include "store/mesh_writer.h"

#include "store/storage_keys.h"

namespace diamesh::server {

namespace {

// Collects one page's records and puts (or deletes) the page.
class PageBuilder {
 public:
  PageBuilder(const MeshStore& store, rocksdb::WriteBatch& batch, uint32_t id, int d)
      : store_(store), batch_(batch), id_(id), d_(d), mb_(MaskBytes(d)) {}
  void Add(uint64_t key, const Mask& m) {
    if (IsEmptyMask(m)) return;
    keys_.push_back(key);
    masks_.insert(masks_.end(), m.begin(), m.begin() + mb_);
  }
  // Ends the page (an empty one is deleted when delete_empty).
  void Finish(uint64_t page, bool delete_empty) {
    const std::string k = DiamondKey(id_, page);
    if (keys_.empty()) {
      if (delete_empty) batch_.Delete(store_.diamonds(), k);
    } else {
      batch_.Put(store_.diamonds(), k, DiamondPageValue(d_, keys_.data(), masks_.data(), keys_.size()));
    }
    keys_.clear();
    masks_.clear();
  }

 private:
  const MeshStore& store_;
  rocksdb::WriteBatch& batch_;
  uint32_t id_;
  int d_, mb_;
  std::vector<uint64_t> keys_;
  std::vector<uint8_t> masks_;
};

}  // namespace

void PutRecordPages(const MeshStore& store, rocksdb::WriteBatch& batch, uint32_t id, int d,
                    const RecordMap& records) {
  PageBuilder page(store, batch, id, d);
  bool open = false;
  uint64_t at = 0;
  for (const auto& [key, mask] : records) {
    if (open && DiamondPageOf(d, key) != at) page.Finish(at, false);
    at = DiamondPageOf(d, key);
    open = true;
    page.Add(key, mask);
  }
  if (open) page.Finish(at, false);
}

void PutRecordPageChanges(const MeshStore& store, rocksdb::WriteBatch& batch, uint32_t id, int d,
                          const RecordPages& old_pages, std::span<const RecordChange> changes) {
  PageBuilder page(store, batch, id, d);
  static const DiamondRecords kEmpty;
  for (size_t i = 0; i < changes.size();) {
    const uint64_t first = DiamondPageOf(d, changes[i].key);
    const uint64_t last = first | ((uint64_t{1} << DiamondPageShift(d)) - 1);
    const auto found = old_pages.find(first);
    const DiamondRecords& old = found == old_pages.end() ? kEmpty : found->second;
    size_t r = 0;
    auto add_old = [&] {
      page.Add(old.keys[r], MaskFromBytes(d, old.mask(r)));
      ++r;
    };
    for (; i < changes.size() && changes[i].key <= last; ++i) {
      while (r < old.keys.size() && old.keys[r] < changes[i].key) add_old();
      if (r < old.keys.size() && old.keys[r] == changes[i].key) ++r;
      page.Add(changes[i].key, changes[i].new_mask);
    }
    while (r < old.keys.size()) add_old();
    page.Finish(first, true);
  }
}

void PutExplicitSimplices(const MeshStore& store, rocksdb::WriteBatch& batch, uint32_t id, int d,
                          int grid, const RecordMap& records) {
  std::vector<uint64_t> pts;
  for (const auto& [key, mask] : records) {
    for (int bit = 0; bit < MaskBits(d); ++bit) {
      if (!TestMaskBit(mask.data(), bit)) continue;
      pts.clear();
      const size_t n = DecodePart(d, grid, key, bit, pts);
      for (size_t t = 0; t < n; ++t) {
        batch.Put(store.simplices(), SimplexKey(id, key, bit, static_cast<int>(t)),
                  SimplexValue(d, &pts[t * (d + 1)]));
      }
    }
  }
}

ExpandedChange ExpandChanges(int d, int grid, std::span<const RecordChange> changes) {
  ExpandedChange out;
  for (const RecordChange& rc : changes) {
    for (int bit = 0; bit < MaskBits(d); ++bit) {
      const bool o = TestMaskBit(rc.old_mask.data(), bit), n = TestMaskBit(rc.new_mask.data(), bit);
      if (o == n) continue;
      auto& parts = o ? out.removed_parts : out.added_parts;
      auto& pts = o ? out.removed : out.added;
      const size_t first = pts.size() / (d + 1);
      const size_t count = DecodePart(d, grid, rc.key, bit, pts);
      parts.push_back({rc.key, bit, first, count});
    }
  }
  return out;
}

void PutExplicitChanges(const MeshStore& store, rocksdb::WriteBatch& batch, uint32_t id, int d,
                        const ExpandedChange& change) {
  for (const ExpandedChange::Part& p : change.removed_parts) {
    for (size_t t = 0; t < p.count; ++t) {
      batch.Delete(store.simplices(), SimplexKey(id, p.key, p.bit, static_cast<int>(t)));
    }
  }
  for (const ExpandedChange::Part& p : change.added_parts) {
    for (size_t t = 0; t < p.count; ++t) {
      batch.Put(store.simplices(), SimplexKey(id, p.key, p.bit, static_cast<int>(t)),
                SimplexValue(d, &change.added[(p.first + t) * (d + 1)]));
    }
  }
}

}  // namespace diamesh::server
