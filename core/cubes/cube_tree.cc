#include "core/cubes/cube_tree.h"

#include <algorithm>
#include <bit>

#include "absl/container/flat_hash_set.h"
#include "absl/strings/str_cat.h"

namespace diamesh {
namespace {

// Neighbour offsets rho in {-1,0,1}^d \ {0} with at most max_axes nonzero.
std::vector<std::array<int, kMaxDim>> NeighbourOffsets(int d, Connectivity connect) {
  const int max_axes = connect == Connectivity::kFace ? 1 : connect == Connectivity::kEdge ? d - 1 : d;
  std::vector<std::array<int, kMaxDim>> out;
  int n = 1;
  for (int k = 0; k < d; ++k) n *= 3;
  for (int idx = 0; idx < n; ++idx) {
    std::array<int, kMaxDim> rho{};
    int rest = idx, nonzero = 0;
    for (int k = 0; k < d; ++k) {
      rho[k] = rest % 3 - 1;
      rest /= 3;
      nonzero += rho[k] != 0;
    }
    if (nonzero > 0 && nonzero <= max_axes) out.push_back(rho);
  }
  return out;
}

}  // namespace

absl::StatusOr<CubeTree> CubeTree::Create(const CubeMesh& mesh, int max_level, Connectivity connect) {
  if (absl::Status st = ValidateCubeMesh(mesh); !st.ok()) return st;
  if (max_level < MaxLevelOf(mesh) || max_level > MaxLevel(mesh.dim)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "max level ", max_level, " is outside [", MaxLevelOf(mesh), ", ", MaxLevel(mesh.dim), "]"));
  }
  if (auto bad = FindUnbalancedPair(mesh, connect)) {
    return absl::InvalidArgumentError(absl::StrCat("the mesh is not balanced: ", *bad));
  }
  CubeTree t;
  t.d_ = mesh.dim;
  t.max_level_ = max_level;
  t.connect_ = connect;
  t.corners_.reserve(mesh.cubes.size() * 2);
  for (const Cube& c : mesh.cubes) t.Insert(c, nullptr);
  return t;
}

void CubeTree::Insert(const Cube& c, Change* change) {
  leaves_[AnchorOf(c)] = static_cast<uint8_t>(c.level);
  for (unsigned j = 0; j < (1u << d_); ++j) {
    const uint64_t key = PackPoint(d_, CubeCorner(d_, grid(), c, j));
    if (corners_[key]++ == 0 && change) change->created_vertices.push_back(key);
  }
}

void CubeTree::Erase(const Cube& c, Change* change) {
  leaves_.erase(AnchorOf(c));
  for (unsigned j = 0; j < (1u << d_); ++j) {
    const uint64_t key = PackPoint(d_, CubeCorner(d_, grid(), c, j));
    auto it = corners_.find(key);
    if (--it->second == 0) {
      corners_.erase(it);
      if (change) change->deleted_vertices.push_back(key);
    }
  }
}

Cube CubeTree::Locate(const Point& cell) const {
  const uint64_t key = MortonEncode(d_, max_level_, cell);
  auto it = leaves_.upper_bound(key);
  --it;  // leaves tile the domain, so some anchor is <= key
  const int level = it->second;
  return Cube{level, MortonDecode(d_, level, it->first >> (d_ * (max_level_ - level)))};
}

bool CubeTree::IsLeaf(const Cube& c) const {
  auto it = leaves_.find(AnchorOf(c));
  return it != leaves_.end() && it->second == c.level;
}

std::vector<Cube> CubeTree::LeavesAround(const Point& p) const {
  // The cells of level max_level around p, one per orthant.
  std::vector<Cube> out;
  const int64_t cells = int64_t{1} << max_level_;
  for (unsigned orthant = 0; orthant < (1u << d_); ++orthant) {
    Point cell{};
    bool inside = true;
    for (int k = 0; k < d_; ++k) {
      // p is on grid max_level+1; cell index along k on the side orthant_k.
      const int64_t lo = (static_cast<int64_t>(p[k]) - (((orthant >> k) & 1u) ? 0 : 1)) >> 1;
      // A point strictly inside a cell (odd coordinate) has one cell per axis.
      const int64_t idx = (p[k] & 1u) ? static_cast<int64_t>(p[k]) >> 1 : lo;
      inside = inside && idx >= 0 && idx < cells;
      cell[k] = static_cast<uint32_t>(idx);
    }
    if (!inside) continue;
    const Cube c = Locate(cell);
    if (std::find(out.begin(), out.end(), c) == out.end()) out.push_back(c);
  }
  return out;
}

std::vector<Cube> CubeTree::LeavesInBox(const Point& lo, const Point& hi) const {
  std::vector<Cube> out;
  // Walk the tree from the root, descending where the box meets a split node.
  struct Node { Cube c; };
  std::vector<Cube> stack{Cube{}};
  while (!stack.empty()) {
    const Cube c = stack.back();
    stack.pop_back();
    const int shift = grid() - c.level;
    bool meets = true;
    for (int k = 0; k < d_; ++k) {
      const uint64_t a = uint64_t{c.pos[k]} << shift, b = a + (uint64_t{1} << shift);
      meets = meets && a <= hi[k] && b >= lo[k];
    }
    if (!meets) continue;
    if (IsLeaf(c)) {
      out.push_back(c);
    } else if (c.level < max_level_) {
      for (unsigned j = 0; j < (1u << d_); ++j) stack.push_back(ChildCube(d_, c, j));
    }
  }
  return out;
}

absl::StatusOr<CubeTree::Change> CubeTree::Split(const Cube& leaf, size_t max_new_leaves) {
  if (!IsLeaf(leaf)) {
    return absl::InvalidArgumentError(absl::StrCat("cube ", CubeToString(d_, leaf), " is not a leaf"));
  }
  if (leaf.level >= max_level_) {
    return absl::InvalidArgumentError(absl::StrCat(
        "cube ", CubeToString(d_, leaf), " is at the maximum level ", max_level_));
  }
  const auto offsets = NeighbourOffsets(d_, connect_);
  Change change;
  absl::flat_hash_map<uint64_t, Cube> added_here;  // by anchor, still leaves
  std::vector<Cube> queue{leaf};
  size_t new_leaves = 0;
  while (!queue.empty()) {
    const Cube c = queue.back();
    queue.pop_back();
    if (!IsLeaf(c)) continue;  // split already
    new_leaves += (1u << d_) - 1;
    if (new_leaves > max_new_leaves) {
      for (const auto& [anchor, added] : added_here) change.added.push_back(added);
      Revert(change);
      return absl::ResourceExhaustedError(absl::StrCat(
          "the refinement would add more than ", max_new_leaves, " cubes"));
    }
    Erase(c, &change);
    const uint64_t anchor = AnchorOf(c);
    // A cube added by this call and split again never existed before.
    if (added_here.erase(anchor) == 0) change.removed.push_back(c);
    for (unsigned j = 0; j < (1u << d_); ++j) Insert(ChildCube(d_, c, j), &change);
    // The children are one level finer than c: any neighbour leaf two or
    // more levels coarser than a child must split too.
    for (unsigned j = 0; j < (1u << d_); ++j) {
      const Cube child = ChildCube(d_, c, j);
      added_here[AnchorOf(child)] = child;
      const int64_t side = int64_t{1} << child.level;
      for (const auto& rho : offsets) {
        Point cell{};
        bool inside = true;
        for (int k = 0; k < d_; ++k) {
          const int64_t q = int64_t{child.pos[k]} + rho[k];
          inside = inside && q >= 0 && q < side;
          cell[k] = static_cast<uint32_t>(q << (max_level_ - child.level));
        }
        if (!inside) continue;
        const Cube n = Locate(cell);
        if (n.level < child.level - 1) queue.push_back(n);
      }
    }
  }
  for (const auto& [anchor, c] : added_here) change.added.push_back(c);
  // Vertices created and deleted within the call cancel out.
  auto cancel = [](std::vector<uint64_t>& a, std::vector<uint64_t>& b) {
    absl::flat_hash_set<uint64_t> sa(a.begin(), a.end()), sb(b.begin(), b.end());
    std::erase_if(a, [&](uint64_t k) { return sb.contains(k); });
    std::erase_if(b, [&](uint64_t k) { return sa.contains(k); });
  };
  cancel(change.created_vertices, change.deleted_vertices);
  return change;
}

absl::StatusOr<CubeTree::Change> CubeTree::Merge(const Cube& parent) {
  // Say which of the three cases it is: the cube is no node of the tree,
  // is a leaf, or has children that are split further.
  bool valid = parent.level >= 0 && parent.level <= max_level_;
  for (int k = 0; k < d_ && valid; ++k) valid = (uint64_t{parent.pos[k]} >> parent.level) == 0;
  if (!valid) {
    return absl::InvalidArgumentError(absl::StrCat(
        "cube ", CubeToString(d_, parent), " is no cube of levels 0 to ", max_level_));
  }
  Point cell{};
  for (int k = 0; k < d_; ++k) cell[k] = parent.pos[k] << (max_level_ - parent.level);
  const Cube holder = Locate(cell);
  if (holder.level < parent.level) {
    return absl::FailedPreconditionError(absl::StrCat(
        "cube ", CubeToString(d_, parent), " is not in the mesh: it lies inside the leaf cube ",
        CubeToString(d_, holder)));
  }
  if (holder == parent) {
    return absl::FailedPreconditionError(absl::StrCat(
        "cube ", CubeToString(d_, parent), " is a leaf: it has no children to merge"));
  }
  for (unsigned j = 0; j < (1u << d_); ++j) {
    if (!IsLeaf(ChildCube(d_, parent, j))) {
      return absl::FailedPreconditionError(absl::StrCat(
          "cube ", CubeToString(d_, parent), " cannot be merged: not all its children are leaves"));
    }
  }
  // After the merge no leaf touching parent may be finer than level+1.
  const int min_contact = MinContactDimension(d_, connect_);
  const int shift = grid() - parent.level;
  Point lo{}, hi{};
  for (int k = 0; k < d_; ++k) {
    lo[k] = parent.pos[k] << shift;
    hi[k] = (parent.pos[k] + 1) << shift;
  }
  for (const Cube& c : LeavesInBox(lo, hi)) {
    const int contact = ContactDimension(d_, c, parent);
    if (c.level >= parent.level + 2 && contact < d_ && contact >= min_contact) {
      return absl::FailedPreconditionError(absl::StrCat(
          "merging cube ", CubeToString(d_, parent), " would unbalance it against cube ",
          CubeToString(d_, c)));
    }
  }
  Change change;
  for (unsigned j = 0; j < (1u << d_); ++j) {
    const Cube child = ChildCube(d_, parent, j);
    Erase(child, &change);
    change.removed.push_back(child);
  }
  Insert(parent, &change);
  change.added.push_back(parent);
  return change;
}

void CubeTree::Revert(const Change& change) {
  for (const Cube& c : change.added) Erase(c, nullptr);
  for (const Cube& c : change.removed) Insert(c, nullptr);
}

CubeMesh CubeTree::ToMesh() const {
  CubeMesh m{d_, {}};
  m.cubes.reserve(leaves_.size());
  for (const auto& [anchor, level] : leaves_) {
    m.cubes.push_back(Cube{level, MortonDecode(d_, level, anchor >> (d_ * (max_level_ - level)))});
  }
  return m;
}

size_t CubeTree::MemoryBytes() const {
  // btree nodes hold the values with about a third more in node overhead;
  // a flat table holds capacity slots and one control byte per slot.
  return leaves_.size() * sizeof(std::pair<uint64_t, uint8_t>) * 4 / 3 +
         corners_.capacity() * (sizeof(std::pair<uint64_t, uint32_t>) + 1);
}

}  // namespace diamesh
