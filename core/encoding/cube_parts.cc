#include "core/encoding/cube_parts.h"

#include "absl/container/flat_hash_set.h"
#include "absl/strings/str_cat.h"
#include "core/bisection/cube_template.h"
#include "core/bisection/diamond.h"
#include "core/encoding/diamond_encoding.h"
#include "core/encoding/mask.h"
#include "core/util/radix_sort.h"

namespace diamesh {

namespace {

// One cube's parts (Algorithm 2's groups, as AppendCubeParts states them)
// from its refined template faces, handed to emit(key, bit). bits, when not
// null, caches each group's mask bit by position parity (tpl.groups.size()
// << d entries, -1 until found): the bit depends only on the group and on
// the frame's orientation.
template <typename Emit>
void EmitCubeParts(int d, const CubeTemplate& tpl, const CubeFrame& frame, const Cube& cube,
                   const uint64_t* refined, int16_t* bits, Emit&& emit) {
  auto test = [&](int idx) { return (refined[idx >> 6] >> (idx & 63)) & 1u; };
  auto point = [&](int idx) { return UnpackPoint(d, frame.Key(tpl.rho[idx], d)); };
  if (!test(tpl.centre)) {  // the Kuhn simplices: all d parts of the cube's 0-diamond
    const uint64_t key = CentreKey(d, point(tpl.centre));
    for (int k = 0; k < d; ++k) emit(key, k);
    return;
  }
  unsigned parity = 0;
  for (int k = 0; k < d; ++k) parity |= (cube.pos[k] & 1u) << k;
  for (size_t gi = 0; gi < tpl.groups.size(); ++gi) {
    const CubeTemplate::Group& g = tpl.groups[gi];
    if (!((g.face == CubeTemplate::kNever || !test(g.face)) && test(g.parent))) continue;
    // The group's simplices share one part; its first simplex names it.
    const uint16_t* pts = &tpl.points[size_t{g.first} * (d + 1)];
    Point c;
    if (g.face == CubeTemplate::kNever) {  // a half-size cube's 0-diamond
      const Point a = point(pts[0]), b = point(pts[d - g.cls]);
      for (int k = 0; k < d; ++k) c[k] = static_cast<uint32_t>((uint64_t{a[k]} + b[k]) / 2);
    } else {
      c = point(g.face);
    }
    int16_t found = -1;
    int16_t& bit = bits ? bits[(gi << d) | parity] : found;
    if (bit < 0) {
      SimplexPoints sp{};
      for (int v = 0; v <= d; ++v) sp[v] = point(pts[v]);
      bit = static_cast<int16_t>(MaskBitOf(d, g.cls, c, sp));
    }
    emit(CentreKey(d, c), bit);
  }
}

}  // namespace

void AppendCubeParts(int d, int grid, const Cube& cube,
                     const std::function<bool(uint64_t)>& is_vertex,
                     bool refine_every_cube_centre, std::vector<DiamondPart>& parts) {
  const CubeTemplate& tpl = CubeTemplateFor(d);
  const CubeFrame frame = CubeFrameOf(d, grid, cube);
  LocalSet refined;
  bool any = false;
  for (size_t e = 0; e < tpl.edges.size(); ++e) {
    if (is_vertex(frame.Key(tpl.rho[tpl.edges[e]], d))) {
      const LocalSet& add = tpl.faces_containing_edge[e];
      for (int w = 0; w < tpl.words; ++w) refined.w[w] |= add.w[w];
      any = true;
    }
  }
  if (!any && refine_every_cube_centre) refined.set(tpl.centre);
  EmitCubeParts(d, tpl, frame, cube, refined.w.data(), nullptr,
                [&](uint64_t key, int bit) { parts.push_back({key, bit}); });
}

absl::StatusOr<DiamondRecords> EncodeCubes(const CubeMesh& mesh,
                                           const TriangulateOptions& options) {
  const int d = mesh.dim;
  const CubeTemplate& tpl = CubeTemplateFor(d);
  std::vector<int16_t> bits(tpl.groups.size() << d, -1);
  std::vector<KeyValue> parts;
  parts.reserve(mesh.cubes.size() * 8);
  int grid = 0;
  auto add_cube = [&](size_t i, const uint64_t* refined) {
    const Cube& cube = mesh.cubes[i];
    EmitCubeParts(d, tpl, CubeFrameOf(d, grid, cube), cube, refined, bits.data(),
                  [&](uint64_t key, int bit) { parts.push_back({key, static_cast<uint32_t>(bit)}); });
  };
  Triangulator triangulator;
  if (absl::Status st = triangulator.ForEachRefinedFaces(mesh, options, add_cube, &grid);
      !st.ok()) {
    return st;
  }
  if (parts.size() >= (size_t{1} << 32)) {  // the sort's limit
    return absl::ResourceExhaustedError(
        absl::StrCat("EncodeCubes: ", parts.size(), " diamond parts, 2^32 or more"));
  }
  DiamondRecords out;
  out.dim = d;
  out.grid = grid;
  const int mask_bytes = MaskBytes(d);
  std::vector<KeyValue> scratch(parts.size());
  // Centres have coordinates <= 2^grid: grid + 1 bits per axis.
  RadixSortInRuns(parts.data(), scratch.data(), parts.size(), d * (grid + 1),
                  [&](const KeyValue* run, size_t m) {
                    for (size_t r = 0; r < m; ++r) {
                      if (out.keys.empty() || out.keys.back() != run[r].key) {
                        out.keys.push_back(run[r].key);
                        out.masks.resize(out.masks.size() + mask_bytes, 0);
                      }
                      SetMaskBit(&out.masks[out.masks.size() - mask_bytes],
                                 static_cast<int>(run[r].value));
                    }
                  });
  return out;
}

PartsDelta CubePartsDelta(const CubeTree& tree, const CubeTree::Change& change,
                          bool refine_every_cube_centre) {
  const int d = tree.dim();
  const int grid = tree.grid();
  const absl::flat_hash_set<uint64_t> created(change.created_vertices.begin(),
                                              change.created_vertices.end());
  const absl::flat_hash_set<uint64_t> deleted(change.deleted_vertices.begin(),
                                              change.deleted_vertices.end());
  // (anchor, level) names a cube. Not packed as anchor * 64 + level: that
  // takes d * max_level + 6 bits, 66 in 2D at MaxLevel(2) = 30, where it
  // made the root's four children one cube.
  auto anchor = [&](const Cube& c) { return std::make_pair(AnchorKey(d, tree.max_level(), c), c.level); };
  absl::flat_hash_set<std::pair<uint64_t, int>> seen_new, added_set;
  std::vector<Cube> now;  // affected leaves after the change
  for (const Cube& c : change.added) {
    added_set.insert(anchor(c));
    if (seen_new.insert(anchor(c)).second) now.push_back(c);
  }
  for (const auto* set : {&change.created_vertices, &change.deleted_vertices}) {
    for (uint64_t v : *set) {
      for (const Cube& c : tree.LeavesAround(UnpackPoint(d, v))) {
        if (seen_new.insert(anchor(c)).second) now.push_back(c);
      }
    }
  }
  std::vector<Cube> before(change.removed.begin(), change.removed.end());
  for (const Cube& c : now) {
    if (!added_set.contains(anchor(c))) before.push_back(c);
  }
  auto is_vertex_now = [&](uint64_t k) { return tree.IsVertex(k); };
  auto was_vertex = [&](uint64_t k) {
    if (created.contains(k)) return false;
    if (deleted.contains(k)) return true;
    return tree.IsVertex(k);
  };
  std::vector<DiamondPart> old_parts, new_parts;
  for (const Cube& c : before) AppendCubeParts(d, grid, c, was_vertex, refine_every_cube_centre, old_parts);
  for (const Cube& c : now) AppendCubeParts(d, grid, c, is_vertex_now, refine_every_cube_centre, new_parts);
  auto code = [](const DiamondPart& p) { return std::make_pair(p.key, p.bit); };
  absl::flat_hash_set<std::pair<uint64_t, int>> old_set, new_set;
  for (const auto& p : old_parts) old_set.insert(code(p));
  for (const auto& p : new_parts) new_set.insert(code(p));
  PartsDelta delta;
  for (const auto& p : old_parts) {
    if (!new_set.contains(code(p))) delta.removed.push_back(p);
  }
  for (const auto& p : new_parts) {
    if (!old_set.contains(code(p))) delta.added.push_back(p);
  }
  return delta;
}

}  // namespace diamesh
