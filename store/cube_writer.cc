#include "store/cube_writer.h"

#include <algorithm>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/grid/cube_mesh.h"
#include "store/cube_page.h"
#include "store/mesh_reader.h"
#include "store/storage_keys.h"

namespace diamesh::server {
namespace {

struct Keyed {
  uint64_t anchor;
  Cube cube;
  bool added;
};

// Puts the page of cubes (in Morton order, non-empty), or deletes it when
// there are none.
absl::Status PutPage(const MeshStore& store, rocksdb::WriteBatch& batch, uint32_t id, int d,
                     int N, uint64_t page, std::span<const Cube> cubes) {
  const std::string key = CubePageKey(id, page);
  if (cubes.empty()) {
    batch.Delete(store.cubes(), key);
    return absl::OkStatus();
  }
  absl::StatusOr<std::string> value = EncodeCubePage(d, N, CubePageLevels(d, N), page, cubes);
  if (!value.ok()) return value.status();
  batch.Put(store.cubes(), key, *value);
  return absl::OkStatus();
}

// A mesh whose first stored cube is a per-cube entry (the legacy form).
absl::StatusOr<bool> StoredAsEntries(const MeshStore& store, uint32_t id) {
  RangeIterator it(store.db(), store.cubes(), nullptr, MeshPrefix(id), MeshEnd(id));
  if (!it.Valid()) {
    if (absl::Status st = it.status(); !st.ok()) return st;
    return false;
  }
  return it.key().size() == kLegacyCubeKeySize;
}

}  // namespace

absl::Status PutCubes(const MeshStore& store, rocksdb::WriteBatch& batch, uint32_t id, int d,
                      int N, std::span<const Cube> cubes) {
  const int p = CubePageLevels(d, N);
  size_t first = 0;
  uint64_t last_anchor = 0;
  for (size_t i = 0; i < cubes.size(); ++i) {
    const uint64_t a = AnchorKey(d, N, cubes[i]);
    if (i > 0 && a <= last_anchor) {
      return absl::InvalidArgumentError("PutCubes: the cubes are not in Morton order");
    }
    last_anchor = a;
    if (i + 1 == cubes.size() ||
        CubePageOf(d, p, AnchorKey(d, N, cubes[i + 1])) != CubePageOf(d, p, a)) {
      if (absl::Status st = PutPage(store, batch, id, d, N, CubePageOf(d, p, a),
                                    cubes.subspan(first, i + 1 - first));
          !st.ok()) {
        return st;
      }
      first = i + 1;
    }
  }
  return absl::OkStatus();
}

absl::Status PutCubeChanges(const MeshStore& store, rocksdb::WriteBatch& batch, uint32_t id,
                            int d, int N, std::span<const CubeChange> changes) {
  if (changes.empty()) return absl::OkStatus();
  const int p = CubePageLevels(d, N);
  std::vector<Keyed> keyed;
  keyed.reserve(changes.size());
  for (const CubeChange& c : changes) keyed.push_back({AnchorKey(d, N, c.cube), c.cube, c.added});
  // By anchor, and for one anchor the removed leaf first.
  std::sort(keyed.begin(), keyed.end(), [](const Keyed& a, const Keyed& b) {
    return a.anchor != b.anchor ? a.anchor < b.anchor : a.added < b.added;
  });
  auto conflict = [&](const Keyed& k, const char* what) {
    return absl::DataLossError(absl::StrCat("corrupt record: cubes of mesh ", id, ": the ",
                                            k.added ? "added" : "removed", " leaf of level ",
                                            k.cube.level, " at anchor ", k.anchor, " ", what));
  };
  // stored (Morton order) with the changes of keyed[lo, hi) applied.
  auto apply = [&](const std::vector<Cube>& stored, size_t lo, size_t hi,
                   std::vector<Cube>& out) -> absl::Status {
    out.clear();
    size_t s = 0;
    for (size_t k = lo; k < hi; ++k) {
      const Keyed& ch = keyed[k];
      for (; s < stored.size() && AnchorKey(d, N, stored[s]) < ch.anchor; ++s) out.push_back(stored[s]);
      const bool here = s < stored.size() && AnchorKey(d, N, stored[s]) == ch.anchor;
      if (!ch.added) {
        if (!here || stored[s].level != ch.cube.level) return conflict(ch, "is not stored");
        ++s;
      } else {
        if (here) return conflict(ch, "is stored already");
        out.push_back(ch.cube);
      }
    }
    out.insert(out.end(), stored.begin() + s, stored.end());
    return absl::OkStatus();
  };

  std::vector<Cube> stored, next;
  absl::StatusOr<bool> legacy = StoredAsEntries(store, id);
  if (!legacy.ok()) return legacy.status();
  if (*legacy) {
    // Once: the whole mesh, changed, as pages in place of the entries.
    CubeMesh mesh;
    if (absl::Status st = LoadCubes(store, nullptr, id, d, N, &mesh); !st.ok()) return st;
    stored = std::move(mesh.cubes);
    if (absl::Status st = apply(stored, 0, keyed.size(), next); !st.ok()) return st;
    batch.DeleteRange(store.cubes(), MeshPrefix(id), MeshEnd(id));
    return PutCubes(store, batch, id, d, N, next);
  }
  rocksdb::ReadOptions ro;
  std::string value;
  for (size_t lo = 0; lo < keyed.size();) {
    const uint64_t page = CubePageOf(d, p, keyed[lo].anchor);
    size_t hi = lo;
    while (hi < keyed.size() && CubePageOf(d, p, keyed[hi].anchor) == page) ++hi;
    stored.clear();
    const std::string key = CubePageKey(id, page);
    const rocksdb::Status got = store.db()->Get(ro, store.cubes(), key, &value);
    if (got.ok()) {
      if (absl::Status st = DecodeCubePage(d, N, p, page, value, stored); !st.ok()) return st;
    } else if (!got.IsNotFound()) {
      return FromRocks(got, "read a cube page");
    }
    if (absl::Status st = apply(stored, lo, hi, next); !st.ok()) return st;
    if (absl::Status st = PutPage(store, batch, id, d, N, page, next); !st.ok()) {
      return absl::DataLossError(absl::StrCat("corrupt record: cubes of mesh ", id,
                                              " changed: ", std::string(st.message())));
    }
    lo = hi;
  }
  return absl::OkStatus();
}

}  // namespace diamesh::server
