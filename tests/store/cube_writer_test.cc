// The cube page writer (store/cube_writer.h) and LoadCubes: after random
// split and merge sequences, PutCubeChanges leaves exactly the pages that a
// full rewrite writes; a store written with per-cube entries still loads,
// and its first change rewrites it as pages.
#include "store/cube_writer.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <algorithm>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "core/cubes/cube_tree.h"
#include "store/cube_page.h"
#include "store/mesh_reader.h"
#include "store/mesh_store.h"
#include "store/storage_keys.h"

namespace diamesh::server {
namespace {

class TempStore {
 public:
  TempStore() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "diamesh_cubes_XXXXXX").string();
    EXPECT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
    absl::StatusOr<std::unique_ptr<MeshStore>> s = MeshStore::Open(dir_);
    EXPECT_TRUE(s.ok()) << s.status();
    store_ = *std::move(s);
  }
  ~TempStore() {
    store_.reset();
    std::filesystem::remove_all(dir_);
  }
  MeshStore& operator*() { return *store_; }
  MeshStore* operator->() { return store_.get(); }

 private:
  std::string dir_;
  std::unique_ptr<MeshStore> store_;
};

// The cubes CF entries of mesh id, keys without the id.
std::map<std::string, std::string> Entries(MeshStore& store, uint32_t id) {
  std::map<std::string, std::string> out;
  RangeIterator it(store.db(), store.cubes(), nullptr, MeshPrefix(id), MeshEnd(id));
  for (; it.Valid(); it.Next()) out[it.key().ToString().substr(4)] = it.value().ToString();
  EXPECT_TRUE(it.status().ok());
  return out;
}

void Write(MeshStore& store, rocksdb::WriteBatch& batch) {
  ASSERT_TRUE(store.Write(&batch, false).ok());
  batch.Clear();
}

// Full rewrite of mesh `full` from the tree.
void Rewrite(MeshStore& store, uint32_t full, const CubeTree& tree) {
  rocksdb::WriteBatch batch;
  batch.DeleteRange(store.cubes(), MeshPrefix(full), MeshEnd(full));
  const CubeMesh leaves = tree.ToMesh();
  ASSERT_TRUE(PutCubes(store, batch, full, tree.dim(), tree.max_level(), leaves.cubes).ok());
  Write(store, batch);
}

// Net changes, as the state layer keeps them: +1 added, -1 removed.
using Net = std::map<std::pair<uint64_t, int>, std::pair<Cube, int>>;

void Note(const CubeTree& tree, const CubeTree::Change& ch, Net& net) {
  auto note = [&](const Cube& c, int sign) {
    const std::pair<uint64_t, int> k{AnchorKey(tree.dim(), tree.max_level(), c), c.level};
    auto& e = net[k];
    e.first = c;
    e.second += sign;
    if (e.second == 0) net.erase(k);
  };
  for (const Cube& c : ch.removed) note(c, -1);
  for (const Cube& c : ch.added) note(c, +1);
}

// Random leaves split, random parents merged, a few per commit; after each
// commit mesh 1 (PutCubeChanges) equals mesh 2 (PutCubes of the tree).
void RandomSequence(int d, int N, uint64_t seed, int commits, size_t max_leaves) {
  TempStore store;
  std::mt19937_64 rng(seed);
  CubeTree tree = *CubeTree::Create(CubeMesh{d, {Cube{}}}, N);
  {
    rocksdb::WriteBatch batch;
    const CubeMesh leaves = tree.ToMesh();
    ASSERT_TRUE(PutCubes(*store, batch, 1, d, N, leaves.cubes).ok());
    Write(*store, batch);
  }
  const int root = N - CubePageLevels(d, N);
  int merges = 0, big_merges = 0, deepest = 0;
  Point focus{};
  for (int commit = 0; commit < commits; ++commit) {
    // Periods of 20 commits with a focus cell: 10 that grow the mesh, mostly
    // splitting towards the focus (so leaves reach the finest level), then
    // 10 that shrink it, mostly merging back up the focus's path (so leaves
    // larger than a page come back).
    if (commit % 20 == 0) {
      for (int k = 0; k < d; ++k) focus[k] = static_cast<uint32_t>(rng() & ((uint64_t{1} << N) - 1));
    }
    const bool grow = commit % 20 < 10;
    Net net;
    const int ops = 1 + static_cast<int>(rng() % 4);
    for (int op = 0; op < ops; ++op) {
      const bool at_focus = rng() % 10 < (grow ? 9 : 7);
      const int times = grow && at_focus ? 1 + static_cast<int>(rng() % 3) : 1;
      for (int t = 0; t < times; ++t) {
        Cube leaf = tree.Locate(focus);
        if (!at_focus) {
          const std::vector<Cube> leaves = tree.ToMesh().cubes;
          leaf = leaves[rng() % leaves.size()];
        }
        if (grow) {
          if (leaf.level == N || tree.size() > max_leaves) continue;
          absl::StatusOr<CubeTree::Change> ch = tree.Split(leaf);
          ASSERT_TRUE(ch.ok()) << ch.status();
          Note(tree, *ch, net);
          deepest = std::max(deepest, leaf.level + 1);
          continue;
        }
        if (leaf.level == 0) continue;
        Cube parent{leaf.level - 1, {}};
        for (int k = 0; k < d; ++k) parent.pos[k] = leaf.pos[k] >> 1;
        absl::StatusOr<CubeTree::Change> ch = tree.Merge(parent);
        if (!ch.ok()) continue;  // not mergeable: fine
        ++merges;
        big_merges += parent.level < root;
        Note(tree, *ch, net);
      }
    }
    std::vector<CubeChange> changes;
    for (const auto& [k, e] : net) changes.push_back({e.first, e.second > 0});
    std::shuffle(changes.begin(), changes.end(), rng);  // any order will do
    rocksdb::WriteBatch batch;
    ASSERT_TRUE(PutCubeChanges(*store, batch, 1, d, N, changes).ok());
    Write(*store, batch);
    Rewrite(*store, 2, tree);
    ASSERT_EQ(Entries(*store, 1), Entries(*store, 2)) << "d=" << d << " commit " << commit;
  }
  CubeMesh loaded;
  ASSERT_TRUE(LoadCubes(*store, nullptr, 1, d, N, &loaded).ok());
  EXPECT_EQ(loaded.cubes, tree.ToMesh().cubes);
  EXPECT_GT(merges, 0);
  EXPECT_GT(deepest, root) << "no leaf smaller than a page";
  EXPECT_GT(Entries(*store, 1).size(), 1u);
  std::printf("d=%d N=%d: %zu leaves in %zu pages, %d merges (%d into a leaf larger than a page), "
              "finest split to level %d\n",
              d, N, loaded.cubes.size(), Entries(*store, 1).size(), merges, big_merges, deepest);
}

TEST(CubeWriter, ChangesEqualAFullRewriteAfterRandomSplitsAndMerges) {
  // Pages span CubePageLevels(d, N) levels: 7, 5 and 3 here, so roots of
  // level 2 and leaves larger than a page.
  RandomSequence(2, 9, 21, 120, 20000);
  RandomSequence(3, 7, 31, 80, 20000);
  RandomSequence(4, 5, 41, 60, 20000);
}

// Down a path to the finest level one split per commit, then back up to
// the root one merge per commit (the deepest leaves first): splits and
// merges of leaves larger than a page, pages emptied and deleted.
TEST(CubeWriter, ChangesDownToTheFinestLevelAndBackToTheRoot) {
  for (int d = 2; d <= 4; ++d) {
    const int N = CubePageLevels(d, MaxLevel(d)) + 2, root = N - CubePageLevels(d, N);
    TempStore store;
    CubeTree tree = *CubeTree::Create(CubeMesh{d, {Cube{}}}, N);
    rocksdb::WriteBatch batch;
    ASSERT_TRUE(PutCubes(*store, batch, 1, d, N, tree.ToMesh().cubes).ok());
    Write(*store, batch);
    auto commit = [&](const CubeTree::Change& ch) {
      Net net;
      Note(tree, ch, net);
      std::vector<CubeChange> changes;
      for (const auto& [k, e] : net) changes.push_back({e.first, e.second > 0});
      ASSERT_TRUE(PutCubeChanges(*store, batch, 1, d, N, changes).ok());
      Write(*store, batch);
      Rewrite(*store, 2, tree);
      ASSERT_EQ(Entries(*store, 1), Entries(*store, 2)) << "d=" << d;
    };
    Point focus{};
    for (int k = 0; k < d; ++k) focus[k] = (uint32_t{1} << N) / 3;
    size_t most = 0;
    for (Cube leaf = tree.Locate(focus); leaf.level < N; leaf = tree.Locate(focus)) {
      absl::StatusOr<CubeTree::Change> ch = tree.Split(leaf);
      ASSERT_TRUE(ch.ok());
      commit(*ch);
      most = std::max(most, Entries(*store, 1).size());
    }
    int big_merges = 0;
    for (bool merged = true; merged && tree.size() > 1;) {
      merged = false;
      std::vector<Cube> leaves = tree.ToMesh().cubes;
      std::stable_sort(leaves.begin(), leaves.end(),
                       [](const Cube& a, const Cube& b) { return a.level > b.level; });
      for (const Cube& leaf : leaves) {
        if (leaf.level == 0) continue;
        Cube parent{leaf.level - 1, {}};
        for (int k = 0; k < d; ++k) parent.pos[k] = leaf.pos[k] >> 1;
        absl::StatusOr<CubeTree::Change> ch = tree.Merge(parent);
        if (!ch.ok()) continue;
        commit(*ch);
        big_merges += parent.level < root;
        merged = true;
        break;
      }
    }
    EXPECT_EQ(tree.size(), 1u);
    EXPECT_GT(big_merges, 0);
    EXPECT_GT(most, 1u);
    EXPECT_EQ(Entries(*store, 1).size(), 1u);  // the root's page alone
  }
}

TEST(CubeWriter, ChangesAtTheFinestLevel) {
  for (int d = 2; d <= 4; ++d) RandomSequence(d, MaxLevel(d), 51 + d, 60, 6000);
}

TEST(CubeWriter, ChangesThatTheStoreContradictsAreDataLoss) {
  TempStore store;
  const int d = 2, N = 3;
  CubeTree tree = *CubeTree::Create(CubeMesh{d, {Cube{}}}, N);
  rocksdb::WriteBatch batch;
  ASSERT_TRUE(PutCubes(*store, batch, 1, d, N, tree.ToMesh().cubes).ok());
  Write(*store, batch);
  const std::vector<CubeChange> gone = {{Cube{1, {1, 1}}, false}};  // not stored
  EXPECT_EQ(PutCubeChanges(*store, batch, 1, d, N, gone).code(), absl::StatusCode::kDataLoss);
  const std::vector<CubeChange> twice = {{Cube{0, {}}, true}};  // stored already
  EXPECT_EQ(PutCubeChanges(*store, batch, 1, d, N, twice).code(), absl::StatusCode::kDataLoss);
  // A removal without what fills the hole leaves no tiling.
  const std::vector<CubeChange> hole = {{Cube{0, {}}, false}, {Cube{1, {0, 0}}, true}};
  EXPECT_EQ(PutCubeChanges(*store, batch, 1, d, N, hole).code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(PutCubes(*store, batch, 1, d, N, std::vector<Cube>{Cube{1, {1, 0}}, Cube{1, {0, 0}}}).code(),
            absl::StatusCode::kInvalidArgument);
  // A damaged page.
  batch.Clear();
  batch.Put(store->cubes(), CubePageKey(1, 0), std::string("\x03\x07", 2));
  Write(*store, batch);
  const std::vector<CubeChange> split = {{Cube{0, {}}, false}};
  EXPECT_EQ(PutCubeChanges(*store, batch, 1, d, N, split).code(), absl::StatusCode::kDataLoss);
  CubeMesh loaded;
  EXPECT_EQ(LoadCubes(*store, nullptr, 1, d, N, &loaded).code(), absl::StatusCode::kDataLoss);
}

// A store of the per-cube entries written before the pages: it loads; the
// first change rewrites all of it as pages; both forms in one mesh are
// DATA_LOSS.
TEST(CubeWriter, PerCubeEntriesStillLoadAndTurnIntoPages) {
  TempStore store;
  const int d = 3, N = 6;
  std::mt19937_64 rng(5);
  CubeTree tree = *CubeTree::Create(CubeMesh{d, {Cube{}}}, N);
  for (int i = 0; i < 40; ++i) {
    const std::vector<Cube> leaves = tree.ToMesh().cubes;
    const Cube leaf = leaves[rng() % leaves.size()];
    if (leaf.level < N) {
      ASSERT_TRUE(tree.Split(leaf).ok());
    }
  }
  rocksdb::WriteBatch batch;
  for (const Cube& c : tree.ToMesh().cubes) {
    batch.Put(store->cubes(), LegacyCubeKey(1, AnchorKey(d, N, c), c.level), LegacyCubeValue());
  }
  Write(*store, batch);
  CubeMesh loaded;
  ASSERT_TRUE(LoadCubes(*store, nullptr, 1, d, N, &loaded).ok());
  EXPECT_EQ(loaded.cubes, tree.ToMesh().cubes);

  const std::vector<Cube> leaves = tree.ToMesh().cubes;
  Cube leaf = leaves[0];
  for (const Cube& c : leaves) {
    if (c.level < N) leaf = c;
  }
  absl::StatusOr<CubeTree::Change> ch = tree.Split(leaf);
  ASSERT_TRUE(ch.ok());
  Net net;
  Note(tree, *ch, net);
  std::vector<CubeChange> changes;
  for (const auto& [k, e] : net) changes.push_back({e.first, e.second > 0});
  ASSERT_TRUE(PutCubeChanges(*store, batch, 1, d, N, changes).ok());
  Write(*store, batch);
  Rewrite(*store, 2, tree);
  EXPECT_EQ(Entries(*store, 1), Entries(*store, 2));
  for (const auto& [k, v] : Entries(*store, 1)) EXPECT_EQ(k.size(), kCubePageKeySize - 4);
  ASSERT_TRUE(LoadCubes(*store, nullptr, 1, d, N, &loaded).ok());
  EXPECT_EQ(loaded.cubes, tree.ToMesh().cubes);

  // One stray per-cube entry among the pages.
  batch.Put(store->cubes(), LegacyCubeKey(1, 0, N), LegacyCubeValue());
  Write(*store, batch);
  const absl::Status mixed = LoadCubes(*store, nullptr, 1, d, N, &loaded);
  EXPECT_EQ(mixed.code(), absl::StatusCode::kDataLoss);
  EXPECT_NE(mixed.message().find("mix cube pages and per-cube entries"), std::string::npos) << mixed;
}

}  // namespace
}  // namespace diamesh::server
