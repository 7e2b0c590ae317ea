#include "server/mesh_state.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "core/adapt/interpolation_error.h"
#include "core/bisection/diamond.h"
#include "core/bisection/triangulate.h"
#include "core/cubes/balance.h"
#include "core/encoding/cube_parts.h"
#include "core/encoding/diamond_encoding.h"
#include "core/field/grid_sampling.h"
#include "core/field/synthetic_fields.h"
#include "core/validate/delta_check.h"
#include "core/validate/validate.h"
#include "store/cube_writer.h"
#include "store/mesh_writer.h"
#include "store/storage_keys.h"

namespace diamesh::server {

namespace v1 = diamesh::v1;

namespace {

// The class of the diamond whose centre has this key.
int ClassOfKey(int d, uint64_t key) {
  const Point c = CentreOfKey(d, key);
  uint32_t all = 0;
  for (int k = 0; k < d; ++k) all |= c[k];
  const int s = std::countr_zero(all | (uint32_t{1} << 31));
  int odd = 0;
  for (int k = 0; k < d; ++k) odd += (c[k] >> s) & 1u;
  return d - odd;
}

int64_t SimplicesOfDiamond(int d, int grid, const Point& c) {
  int64_t n = 0;
  Diamond::FromCentre(d, grid, c)->ForEachSimplex(
      [&](int, const Point&, const SimplexPoints&) { ++n; });
  return n;
}

// Whether the closed cell [a, b] (unit coordinates) meets the box: on every
// axis their interiors overlap, or, on an axis where the box is flat, the
// cell's closed extent contains it. So a box [0, 0.5] does not pick the
// cells that only touch the plane x = 0.5 from the other side.
bool Meets(int d, const UnitBox& box, const double* a, const double* b) {
  for (int k = 0; k < d; ++k) {
    if (box.lo[k] < box.hi[k]) {
      if (!(a[k] < box.hi[k] && b[k] > box.lo[k])) return false;
    } else if (!(a[k] <= box.lo[k] && box.lo[k] <= b[k])) {
      return false;
    }
  }
  return true;
}

bool CubeMeets(int d, int N, const UnitBox& box, const Cube& c) {
  double a[kMaxDim], b[kMaxDim];
  const double inv = std::ldexp(1.0, -c.level);
  for (int k = 0; k < d; ++k) {
    a[k] = c.pos[k] * inv;
    b[k] = (c.pos[k] + 1) * inv;
  }
  (void)N;
  return Meets(d, box, a, b);
}

// The diamond's domain lies in the cube of side 2^(s+1) around its centre.
bool DiamondMeets(int d, int grid, const UnitBox& box, const Diamond& dm) {
  double a[kMaxDim], b[kMaxDim];
  const double inv = std::ldexp(1.0, -grid);
  const double h = std::ldexp(1.0, dm.scale());
  for (int k = 0; k < d; ++k) {
    a[k] = std::max(0.0, (dm.centre()[k] - h) * inv);
    b[k] = std::min(1.0, (dm.centre()[k] + h) * inv);
  }
  return Meets(d, box, a, b);
}





uint64_t FactorialOf(int d) { return static_cast<uint64_t>(Factorial(d)); }

// The level-L cells [i 2^-L, (i+1) 2^-L] along one axis that Meets counts
// for the box's extent [lo, hi] on that axis. Exact: scaling by 2^L is.
uint64_t CellsMeetingOnAxis(double lo, double hi, int level) {
  const double side = std::ldexp(1.0, level);
  const double a = std::ldexp(lo, level), b = std::ldexp(hi, level);
  double first, last;
  if (lo < hi) {
    first = std::floor(a);     // the first i with i + 1 > a
    last = std::ceil(b) - 1;   // the last i with i < b
  } else {
    first = std::ceil(a) - 1;  // i <= a <= i + 1
    last = std::floor(a);
  }
  first = std::max(first, 0.0);
  last = std::min(last, side - 1);
  return last < first ? 0 : static_cast<uint64_t>(last - first + 1);
}

// refine_box to level L on a CUBES mesh: every level-L cell that meets the
// box ends up covered by leaves of level >= L (distinct per cell), and
// every leaf has at least d! simplices (Theorem 5.1).
uint64_t CubesBoxLowerBound(int d, const UnitBox& box, int level) {
  uint64_t cells = 1;
  for (int k = 0; k < d; ++k) {
    cells = SaturatingMul(cells, CellsMeetingOnAxis(box.lo[k], box.hi[k], level));
  }
  return SaturatingMul(cells, FactorialOf(d));
}

// refine_box to level L on a DIAMONDS mesh: afterwards every simplex over
// the box's interior belongs to a diamond of cube level >= L, whose
// simplices have volume <= 2^(-dL) / d!; together they cover the box. So
// the count is at least the ceiling of the true product; the computed one
// is within a few ulps of it, and 1e-12 below it is under the true one.
uint64_t DiamondsBoxLowerBound(int d, const UnitBox& box, int level) {
  double vol = 1;
  for (int k = 0; k < d; ++k) vol *= box.hi[k] - box.lo[k];
  const double n = std::ceil(std::ldexp(vol, d * level) * static_cast<double>(FactorialOf(d)) *
                             (1 - 1e-12));
  if (!(n > 0)) return 0;
  if (n >= 1.8e19) return UINT64_MAX;
  return static_cast<uint64_t>(n);
}

}  // namespace


absl::Status CheckCellLimit(std::string_view what, const CountEstimate& estimate,
                            std::string_view unit, uint64_t limit) {
  if (estimate.kind == CountEstimate::kAtMost || estimate.count <= limit) return absl::OkStatus();
  return absl::ResourceExhaustedError(absl::StrCat(
      std::string(what), " would make ", estimate.kind == CountEstimate::kAtLeast ? "at least " : "",
      estimate.count == UINT64_MAX ? std::string("more than 2^64") : absl::StrCat(estimate.count),
      " ", std::string(unit), ", over the server's limit of ", limit, " (--max-cells)"));
}

absl::Status ValidateMeshName(const std::string& name, const char* field) {
  if (name.empty() || name.size() > 128) {
    return BadArg(field, absl::StrCat("must have 1 to 128 characters, not ", name.size()));
  }
  for (char ch : name) {
    const bool ok = (ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') ||
                    (ch >= '0' && ch <= '9') || ch == '_' || ch == '.' || ch == '-';
    if (!ok) return BadArg(field, "only the characters [A-Za-z0-9_.-] are allowed");
  }
  return absl::OkStatus();
}

struct MeshState::Delta {
  // CUBES: the tree changes in order, and the net parts and cubes changes.
  std::vector<CubeTree::Change> changes;
  absl::flat_hash_map<std::pair<uint64_t, int>, int> parts;
  absl::flat_hash_map<std::pair<uint64_t, int>, std::pair<Cube, int>> cubes;  // (anchor, level)
  // DIAMONDS: (refined?, centre) in order.
  std::vector<std::pair<bool, Point>> ops;
  // The running change of the simplex count.
  int64_t simplices = 0;
  bool empty() const { return changes.empty() && ops.empty(); }
};

struct MeshState::CubesBuild {
  std::optional<CubeTree> tree;
  RecordMap records;
  absl::flat_hash_map<uint64_t, uint32_t> uses;
  uint64_t simplices = 0;
  uint64_t vertices = 0;
};

MeshState::~MeshState() = default;

bool MeshState::stores_diamonds() const { return storage_ != v1::STORAGE_FORM_EXPLICIT; }
bool MeshState::stores_explicit() const {
  return storage_ == v1::STORAGE_FORM_EXPLICIT || storage_ == v1::STORAGE_FORM_BOTH;
}

absl::Status MeshState::ValidateCreate(const v1::CreateMeshRequest& req) {
  if (absl::Status st = ValidateMeshName(req.name()); !st.ok()) return st;
  const int d = req.dim();
  if (!IsSupportedDim(d)) {
    return BadArg("dim", absl::StrCat(d, " is outside [", kMinDim, ", ", kMaxDim, "]"));
  }
  if (req.kind() != v1::MESH_KIND_CUBES && req.kind() != v1::MESH_KIND_DIAMONDS) {
    return BadArg("kind", "must be MESH_KIND_CUBES or MESH_KIND_DIAMONDS");
  }
  const int max = req.kind() == v1::MESH_KIND_CUBES ? MaxLevel(d) : MaxGridLevel(d);
  if (req.max_level() < 1 || req.max_level() > max) {
    return BadArg("max_level", absl::StrCat(req.max_level(), " is outside [1, ", max, "] for ",
                                            req.kind() == v1::MESH_KIND_CUBES ? "CUBES" : "DIAMONDS",
                                            " meshes of dimension ", d));
  }
  if (!v1::StorageForm_IsValid(req.storage())) {
    return BadArg("storage", absl::StrCat("unknown storage form ", req.storage()));
  }
  if (req.has_field()) {
    const int N = req.max_level();
    switch (req.field().source_case()) {
      case v1::FieldSpec::kSynthetic: {
        const std::string& name = req.field().synthetic().kind();
        const auto kind = ParseSyntheticKind(name);
        if (!kind) {
          return BadArg("field.synthetic.kind",
                        absl::StrCat("unknown field '", name, "'; one of ",
                                     std::string(kSyntheticKindNames)));
        }
        const bool only3d = *kind == SyntheticKind::kMarschnerLobb || *kind == SyntheticKind::kHydrogen;
        if (only3d && d != 3) {
          return BadArg("field.synthetic.kind", absl::StrCat("'", name, "' is defined in 3D only"));
        }
        if (absl::Status st = CheckVertexGridLevel(d, N); !st.ok()) {
          return BadArg("field", std::string(st.message()));
        }
        break;
      }
      case v1::FieldSpec::kUploaded:
        if (absl::Status st = CheckVertexGridLevel(d, N); !st.ok()) {
          return BadArg("field", std::string(st.message()));
        }
        break;
      case v1::FieldSpec::SOURCE_NOT_SET:
        break;
    }
  }
  return absl::OkStatus();
}

void MeshState::InitConstants(uint32_t id, const v1::Mesh& m) {
  id_ = id;
  name_ = m.name();
  d_ = m.dim();
  N_ = m.max_level();
  kind_ = m.kind();
  storage_ = m.storage() == v1::STORAGE_FORM_UNSPECIFIED ? v1::STORAGE_FORM_DIAMOND : m.storage();
  grid_ = kind_ == v1::MESH_KIND_CUBES ? N_ + 1 : N_;
}

void MeshState::FillCounts(v1::MeshCounts* counts, uint64_t diamonds) const {
  counts->set_cubes(tree_ ? tree_->size() : 0);
  counts->set_diamonds(diamonds);
  counts->set_refined_diamonds(hierarchy_ ? hierarchy_->num_refined() : 0);
  counts->set_simplices(simplices_);
  counts->set_vertices(vertices_);
}

void MeshState::PutRecordsAndExplicit(rocksdb::WriteBatch& batch, const RecordMap& records) const {
  if (stores_diamonds()) PutRecordPages(*store_, batch, id_, d_, records);
  if (stores_explicit()) PutExplicitSimplices(*store_, batch, id_, d_, grid_, records);
}

absl::StatusOr<MeshState::CubesBuild> MeshState::BuildCubes(int d, int N, const CubeMesh& cubes,
                                                            const Limits& limits) {
  const uint64_t fact = FactorialOf(d);
  // Balancing only splits, and every cube has at least d! simplices.
  if (absl::Status st = CheckCellLimit(
          absl::StrCat(cubes.cubes.size(), " cubes (d! = ", fact, " simplices or more each)"),
          {SaturatingMul(cubes.cubes.size(), fact), CountEstimate::kAtLeast}, "simplices",
          limits.max_cells);
      !st.ok()) {
    return st;
  }
  if (cubes.cubes.empty()) return absl::InvalidArgumentError("cubes: no cubes were uploaded");
  if (absl::Status st = ValidateCubeMesh(cubes); !st.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("cubes: ", std::string(st.message())));
  }
  // Every balanced cube has d! simplices or more: the balancer stops, before
  // it builds the result, once that is over the limit. Theorem 5.1's bound
  // that fits spares the exact count.
  CubeMesh balanced;
  const CountEstimate made =
      Balancer().Run(cubes, Connectivity::kEdge, balanced, limits.max_cells / fact);
  const uint64_t n = made.count;
  if (absl::Status st = CheckCellLimit(
          absl::StrCat("the edge-balanced mesh of ", made.kind == CountEstimate::kExact ? "" : "at least ",
                       n, " cubes (d! = ", fact, " simplices or more each)"),
          {SaturatingMul(n, fact), CountEstimate::kAtLeast}, "simplices", limits.max_cells);
      !st.ok()) {
    return st;
  }
  if (SimplexCountBound(d, n) > limits.max_cells) {
    const int64_t exact = ClosedFormSimplexCount(balanced);
    if (absl::Status st = CheckCellLimit(
            absl::StrCat("triangulating the edge-balanced mesh of ", n, " cubes"),
            {static_cast<uint64_t>(exact), CountEstimate::kExact}, "simplices", limits.max_cells);
        !st.ok()) {
      return st;
    }
  }
  CubesBuild out;
  absl::StatusOr<CubeTree> tree = CubeTree::Create(balanced, N);
  if (!tree.ok()) return absl::InvalidArgumentError(absl::StrCat("cubes: ", std::string(tree.status().message())));
  TriangulateOptions opt;
  opt.cell_data = true;
  opt.validate = false;
  opt.grid = N + 1;
  absl::StatusOr<SimplexMesh> tri = Triangulate(balanced, opt);
  if (!tri.ok()) return tri.status();
  if (tri->num_simplices() > limits.max_cells) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "the triangulation has ", tri->num_simplices(), " simplices, more than the server's limit of ",
        limits.max_cells, " cells"));
  }
  // From the cubes (equal to encoding tri's simplices, and a fraction of
  // the time); tri is still needed for the vertices' use counts.
  absl::StatusOr<DiamondRecords> rec = EncodeCubes(balanced, opt);
  if (!rec.ok()) return rec.status();
  for (size_t r = 0; r < rec->size(); ++r) {
    out.records.emplace_hint(out.records.end(), rec->keys[r], MaskFromBytes(d, rec->mask(r)));
  }
  std::vector<uint64_t> packed(tri->num_vertices());
  for (size_t v = 0; v < packed.size(); ++v) packed[v] = PackPoint(d, tri->vertex(v));
  out.uses.reserve(packed.size());
  for (uint32_t v : tri->simplices) ++out.uses[packed[v]];
  out.simplices = tri->num_simplices();
  out.vertices = out.uses.size();
  out.tree = *std::move(tree);
  return out;
}

void MeshState::Publish(std::shared_ptr<const rocksdb::Snapshot> snapshot) {
  absl::MutexLock lock(&pub_mu_);
  published_ = current_;
  pub_broken_ = broken_;
  pub_deleted_ = deleted_;
  if (snapshot) {
    // Every change but SetField keeps the field: a reader may have loaded
    // it for the latest version already.
    if (!field_ && current_.has_field_samples() && !versions_.empty() && versions_.back().field) {
      field_ = versions_.back().field;
      field_range_ = field_->range();
    }
    // Older versions whose field is not the current one read it from their
    // snapshot from now on, so that at most one field stays in memory.
    for (KeptVersion& kv : versions_) {
      if (kv.field != field_) kv.field.reset();
    }
    versions_.push_back({current_.version(), std::move(snapshot), current_, field_,
                         current_.has_field_samples()});
    while (versions_.size() > kKeptVersions) versions_.pop_front();
  }
}

absl::StatusOr<std::unique_ptr<MeshState>> MeshState::Create(MeshStore* store, uint32_t id,
                                                             const v1::CreateMeshRequest& req,
                                                             const Limits& limits) {
  if (absl::Status st = ValidateCreate(req); !st.ok()) return st;
  if (absl::Status st = CheckCellLimit(
          absl::StrCat("a new mesh of dimension ", req.dim(), " (the root ",
                       req.kind() == v1::MESH_KIND_CUBES ? "cube" : "diamond", ")"),
          {FactorialOf(req.dim()), CountEstimate::kExact}, "simplices", limits.max_cells);
      !st.ok()) {
    return st;
  }
  std::unique_ptr<MeshState> s(new MeshState());
  // s is not shared yet: the lock costs nothing and lets the analysis check
  // the writer state below.
  absl::MutexLock lock(&s->write_mu_);
  s->store_ = store;
  s->limits_ = limits;
  v1::Mesh m;
  m.set_name(req.name());
  m.set_dim(req.dim());
  m.set_max_level(req.max_level());
  m.set_kind(req.kind());
  m.set_storage(req.storage() == v1::STORAGE_FORM_UNSPECIFIED ? v1::STORAGE_FORM_DIAMOND
                                                               : req.storage());
  if (req.has_field() && req.field().source_case() != v1::FieldSpec::SOURCE_NOT_SET) {
    *m.mutable_field() = req.field();
  }
  m.set_version(1);
  s->InitConstants(id, m);
  m.set_grid(s->grid_);
  const int d = s->d_, N = s->N_;

  RecordMap records;
  if (s->kind_ == v1::MESH_KIND_CUBES) {
    CubeMesh root{d, {Cube{}}};
    absl::StatusOr<CubesBuild> b = BuildCubes(d, N, root, limits);
    if (!b.ok()) return b.status();
    s->tree_ = std::move(b->tree);
    records = std::move(b->records);
    s->vertex_uses_ = std::move(b->uses);
    s->simplices_ = b->simplices;
    s->vertices_ = b->vertices;
  } else {
    absl::StatusOr<DiamondHierarchy> h = DiamondHierarchy::Create(d, N);
    if (!h.ok()) return h.status();
    const DiamondRecords rec = h->Encode();
    for (size_t r = 0; r < rec.size(); ++r) {
      records.emplace(rec.keys[r], MaskFromBytes(d, rec.mask(r)));
    }
    s->simplices_ = CountSimplices(rec, 0, rec.size());
    s->vertices_ = (uint64_t{1} << d) + h->num_refined();
    s->hierarchy_ = *std::move(h);
  }
  std::optional<ScalarField> field;
  if (m.field().source_case() == v1::FieldSpec::kSynthetic) {
    absl::StatusOr<ScalarField> f =
        SampleSynthetic(*ParseSyntheticKind(m.field().synthetic().kind()), d, N);
    if (!f.ok()) return BadArg("field", std::string(f.status().message()));
    field = *std::move(f);
    m.set_has_field_samples(true);
  }
  s->FillCounts(m.mutable_counts(), records.size());

  rocksdb::WriteBatch batch;
  store->DeleteMeshData(batch, id);  // nothing there: ids are fresh; defensive
  if (s->tree_) {
    if (absl::Status st = PutCubes(*store, batch, id, d, N, s->tree_->ToMesh().cubes); !st.ok()) {
      return st;
    }
  }
  s->PutRecordsAndExplicit(batch, records);
  if (field) {
    const int64_t total = field->SampleCount();
    for (uint32_t chunk = 0; chunk < FieldChunks(total); ++chunk) {
      const int64_t at = int64_t{chunk} * kFieldChunkSamples;
      const size_t n = static_cast<size_t>(std::min<int64_t>(kFieldChunkSamples, total - at));
      batch.Put(store->fields(), FieldKey(id, chunk), FieldValue(field->values.data() + at, n));
    }
  }
  batch.Put(store->meshes(), m.name(), EncodeMeshValue(id, m));
  if (absl::Status st = store->Write(&batch, limits.sync); !st.ok()) return st;
  if (field) {
    s->field_range_ = field->range();
    s->field_ = std::make_shared<const ScalarField>(*std::move(field));
  }
  if (!s->stores_diamonds()) s->explicit_records_ = std::move(records);
  s->loaded_ = true;
  s->structure_bytes_ = s->StructureBytes();
  s->current_ = m;
  s->Publish(store->Snapshot());
  return s;
}

absl::StatusOr<std::unique_ptr<MeshState>> MeshState::Load(MeshStore* store, uint32_t id,
                                                           const v1::Mesh& descriptor,
                                                           const Limits& limits) {
  std::unique_ptr<MeshState> s(new MeshState());
  // s is not shared yet: the lock costs nothing and lets the analysis check
  // the writer state below.
  absl::MutexLock lock(&s->write_mu_);
  s->store_ = store;
  s->limits_ = limits;
  const v1::Mesh& m = descriptor;
  const int d = m.dim();
  const bool cubes = m.kind() == v1::MESH_KIND_CUBES;
  if (!IsSupportedDim(d) || (!cubes && m.kind() != v1::MESH_KIND_DIAMONDS) || m.max_level() < 1 ||
      m.max_level() > (cubes ? MaxLevel(d) : MaxGridLevel(d)) ||
      !v1::StorageForm_IsValid(m.storage())) {
    return absl::DataLossError(absl::StrCat("mesh '", m.name(), "': impossible descriptor"));
  }
  s->InitConstants(id, m);
  s->current_ = m;
  s->current_.set_storage(s->storage_);
  s->current_.set_grid(s->grid_);
  s->simplices_ = m.counts().simplices();
  s->vertices_ = m.counts().vertices();
  s->Publish(store->Snapshot());
  return s;
}

absl::Status MeshState::LoadStructures(bool with_field) {
  if (!loaded_) {
    const int d = d_, N = N_;
    std::shared_ptr<const rocksdb::Snapshot> snap = store_->Snapshot();
    const v1::MeshCounts& counts = current_.counts();
    auto loss = [&](const absl::Status& st) ABSL_EXCLUSIVE_LOCKS_REQUIRED(write_mu_) {
      absl::Status out(st.code() == absl::StatusCode::kInvalidArgument ? absl::StatusCode::kDataLoss
                                                                       : st.code(),
                       absl::StrCat("mesh '", name_, "': ", std::string(st.message())));
      if (out.code() == absl::StatusCode::kDataLoss) {
        broken_ = out;
        Publish(nullptr);
      }
      return out;
    };
    // The records, only while loading (the store keeps them).
    DiamondRecords rec;
    rec.dim = d;
    rec.grid = grid_;
    RecordMap explicit_records;
    if (stores_diamonds()) {
      if (absl::Status st = LoadRecordsInBox(*store_, snap.get(), id_, d, grid_, std::nullopt, &rec);
          !st.ok()) {
        return loss(st);
      }
    } else {
      if (absl::Status st =
              LoadRecordsFromExplicit(*store_, snap.get(), id_, d, grid_, &explicit_records);
          !st.ok()) {
        return loss(st);
      }
      rec.keys.reserve(explicit_records.size());
      for (const auto& [key, mask] : explicit_records) {
        rec.keys.push_back(key);
        rec.masks.insert(rec.masks.end(), mask.begin(), mask.begin() + MaskBytes(d));
      }
    }
    const uint64_t simplices = static_cast<uint64_t>(CountSimplices(rec, 0, rec.size()));
    if (simplices != counts.simplices() || rec.size() != counts.diamonds()) {
      return loss(absl::DataLossError(absl::StrCat(
          "the stored records hold ", rec.size(), " diamonds and ", simplices,
          " simplices; the descriptor says ", counts.diamonds(), " and ", counts.simplices())));
    }
    std::optional<CubeTree> tree;
    std::optional<DiamondHierarchy> hierarchy;
    absl::flat_hash_map<uint64_t, uint32_t> uses;
    uint64_t vertices = 0;
    if (kind_ == v1::MESH_KIND_CUBES) {
      CubeMesh mesh;
      if (absl::Status st = LoadCubes(*store_, snap.get(), id_, d, N, &mesh); !st.ok()) return loss(st);
      absl::StatusOr<CubeTree> t = CubeTree::Create(mesh, N);
      if (!t.ok()) return loss(t.status());
      tree = *std::move(t);
      // Vertex uses, from the decoded simplices.
      const size_t cap = std::max<size_t>(65536, MaxSimplicesPerRecord(d));
      std::vector<uint64_t> buf(cap * (d + 1));
      size_t next = 0;
      while (next < rec.size()) {
        const size_t n = DecodeChunk(rec, next, rec.size(), buf.data(), cap);
        for (size_t i = 0; i < n * (d + 1); ++i) ++uses[buf[i]];
      }
      vertices = uses.size();
    } else {
      absl::StatusOr<DiamondHierarchy> h = DiamondHierarchy::FromRecords(rec);
      if (!h.ok()) return loss(h.status());
      hierarchy = *std::move(h);
      vertices = (uint64_t{1} << d) + hierarchy->num_refined();
    }
    if (vertices != counts.vertices() || (tree && tree->size() != counts.cubes())) {
      return loss(absl::DataLossError(absl::StrCat(
          "the stored mesh has ", vertices, " vertices", tree ? absl::StrCat(" and ", tree->size(), " cubes") : "",
          "; the descriptor says ", counts.vertices(),
          tree ? absl::StrCat(" and ", counts.cubes()) : "")));
    }
    tree_ = std::move(tree);
    hierarchy_ = std::move(hierarchy);
    vertex_uses_ = std::move(uses);
    explicit_records_ = std::move(explicit_records);
    simplices_ = simplices;
    vertices_ = vertices;
    loaded_ = true;
    structure_bytes_ = StructureBytes();
  }
  if (with_field && current_.has_field_samples() && !field_) {
    // Through Read, so that readers and the writer share one copy.
    absl::StatusOr<View> v = Read(current_.version());
    if (!v.ok()) {
      if (v.status().code() == absl::StatusCode::kDataLoss) {
        broken_ = v.status();
        Publish(nullptr);
      }
      return v.status();
    }
    field_ = v->field;
    field_range_ = field_->range();
  }
  return absl::OkStatus();
}

size_t MeshState::StructureBytes() const {
  // Slot sizes plus absl's per-slot control byte (flat tables) or node
  // overhead (btrees, about a third over the values).
  auto flat = [](const auto& m, size_t slot) { return m.capacity() * (slot + 1); };
  size_t bytes = flat(vertex_uses_, 16) + explicit_records_.size() * sizeof(Mask) * 4 / 3;
  if (tree_) bytes += tree_->MemoryBytes();
  if (hierarchy_) bytes += hierarchy_->MemoryBytes();
  return bytes;
}

size_t MeshState::ResidentBytes() const {
  size_t bytes = structure_bytes_.load(std::memory_order_relaxed);
  absl::MutexLock lock(&pub_mu_);
  const ScalarField* last = nullptr;
  for (const KeptVersion& kv : versions_) {
    if (kv.field && kv.field.get() != last) bytes += kv.field->values.size() * sizeof(float);
    last = kv.field.get();
  }
  return bytes;
}

bool MeshState::Evict() {
  if (!write_mu_.TryLock()) return false;
  loaded_ = false;
  tree_.reset();
  hierarchy_.reset();
  explicit_records_ = RecordMap();
  vertex_uses_ = absl::flat_hash_map<uint64_t, uint32_t>();
  field_.reset();
  structure_bytes_ = 0;
  {
    absl::MutexLock lock(&pub_mu_);
    for (KeptVersion& kv : versions_) kv.field.reset();
  }
  write_mu_.Unlock();
  return true;
}

absl::Status MeshState::ReadRecords(const std::vector<uint64_t>& keys,
                                    std::vector<RecordChange>* changes, RecordPages* pages) const {
  changes->clear();
  changes->reserve(keys.size());
  for (uint64_t key : keys) {
    RecordChange rc{key};
    if (stores_diamonds()) {
      const uint64_t page = DiamondPageOf(d_, key);
      auto [it, inserted] = pages->try_emplace(page);
      if (inserted) {
        if (absl::Status st = ReadRecordPage(*store_, nullptr, id_, d_, grid_, page, &it->second);
            !st.ok()) {
          return st;
        }
      }
      const std::vector<uint64_t>& k = it->second.keys;
      const auto at = std::lower_bound(k.begin(), k.end(), key);
      if (at != k.end() && *at == key) {
        rc.old_mask = MaskFromBytes(d_, it->second.mask(static_cast<size_t>(at - k.begin())));
        rc.had = true;
      }
    } else if (auto r = explicit_records_.find(key); r != explicit_records_.end()) {
      rc.old_mask = r->second;
      rc.had = true;
    }
    rc.new_mask = rc.old_mask;
    changes->push_back(rc);
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<uint64_t>> MeshState::AllRecordKeys() const {
  if (!stores_diamonds()) {
    std::vector<uint64_t> keys;
    keys.reserve(explicit_records_.size());
    for (const auto& [key, mask] : explicit_records_) keys.push_back(key);
    return keys;
  }
  DiamondRecords rec;
  if (absl::Status st = LoadRecordsInBox(*store_, nullptr, id_, d_, grid_, std::nullopt, &rec);
      !st.ok()) {
    return st;
  }
  return std::move(rec.keys);
}

std::unique_ptr<MeshState> MeshState::Broken(MeshStore* store, uint32_t id,
                                             const v1::Mesh& descriptor, absl::Status error,
                                             const Limits& limits) {
  std::unique_ptr<MeshState> s(new MeshState());
  // s is not shared yet: the lock costs nothing and lets the analysis check
  // the writer state below.
  absl::MutexLock lock(&s->write_mu_);
  s->store_ = store;
  s->limits_ = limits;
  s->id_ = id;
  s->name_ = descriptor.name();
  s->d_ = descriptor.dim();
  s->kind_ = descriptor.kind();
  s->current_ = descriptor;
  s->broken_ = std::move(error);
  s->Publish(nullptr);
  return s;
}

absl::Status MeshState::Usable() const {
  if (deleted_) return absl::NotFoundError(absl::StrCat("mesh '", name_, "' not found"));
  return broken_;
}

absl::StatusOr<v1::Mesh> MeshState::Descriptor() const {
  absl::MutexLock lock(&pub_mu_);
  if (pub_deleted_) return absl::NotFoundError(absl::StrCat("mesh '", name_, "' not found"));
  if (!pub_broken_.ok()) return pub_broken_;
  return published_;
}

std::optional<v1::Mesh> MeshState::ListEntry() const {
  absl::MutexLock lock(&pub_mu_);
  if (pub_deleted_) return std::nullopt;
  return published_;
}

absl::StatusOr<MeshState::View> MeshState::Read(uint64_t version) const {
  View v;
  bool load_field = false;
  {
    absl::MutexLock lock(&pub_mu_);
    if (pub_deleted_) return absl::NotFoundError(absl::StrCat("mesh '", name_, "' not found"));
    if (!pub_broken_.ok()) return pub_broken_;
    if (versions_.empty()) return absl::InternalError("no snapshot");
    const KeptVersion* kept = version == 0 ? &versions_.back() : nullptr;
    for (const KeptVersion& kv : versions_) {
      if (kv.version == version) kept = &kv;
    }
    if (!kept) {
      return absl::OutOfRangeError(absl::StrCat(
          "version ", version, " of mesh '", name_, "' is not held; the server holds versions ",
          versions_.front().version, " to ", versions_.back().version));
    }
    v.mesh = kept->descriptor;
    v.version = kept->version;
    v.snapshot = kept->snapshot;
    v.field = kept->field;
    load_field = kept->has_field && !kept->field;
  }
  if (load_field) {
    // Not loaded yet, or replaced since: the version's snapshot holds it.
    ScalarField f;
    if (absl::Status st = LoadField(*store_, v.snapshot.get(), id_, d_, N_, &f); !st.ok()) {
      return absl::Status(st.code(), absl::StrCat("mesh '", name_, "' version ", v.version,
                                                  ": its field: ", std::string(st.message())));
    }
    v.field = std::make_shared<const ScalarField>(std::move(f));
    // The latest version's field stays for the next reader (ResidentBytes
    // counts it, Evict drops it).
    absl::MutexLock lock(&pub_mu_);
    if (!versions_.empty() && versions_.back().version == v.version && !versions_.back().field) {
      versions_.back().field = v.field;
    }
  }
  return v;
}

absl::Status MeshState::Delete() {
  absl::MutexLock lock(&write_mu_);
  if (deleted_) return absl::NotFoundError(absl::StrCat("mesh '", name_, "' not found"));
  rocksdb::WriteBatch batch;
  store_->DeleteMeshData(batch, id_);
  batch.Delete(store_->meshes(), name_);
  if (absl::Status st = store_->Write(&batch, limits_.sync); !st.ok()) return st;
  deleted_ = true;
  loaded_ = false;
  tree_.reset();
  hierarchy_.reset();
  explicit_records_ = RecordMap();
  vertex_uses_ = {};
  field_.reset();
  structure_bytes_ = 0;
  Publish(nullptr);
  absl::MutexLock plock(&pub_mu_);
  versions_.clear();
  return absl::OkStatus();
}

absl::StatusOr<v1::Mesh> MeshState::SetField(ScalarField field) {
  absl::MutexLock lock(&write_mu_);
  if (absl::Status st = Usable(); !st.ok()) return st;
  if (absl::Status st = CheckVertexGrid(field, N_); !st.ok() || field.dim != d_) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the field is not on the mesh's (2^", N_, "+1)^", d_, " vertex grid"));
  }
  rocksdb::WriteBatch batch;
  batch.DeleteRange(store_->fields(), MeshPrefix(id_), MeshEnd(id_));
  const int64_t total = field.SampleCount();
  for (uint32_t chunk = 0; chunk < FieldChunks(total); ++chunk) {
    const int64_t at = int64_t{chunk} * kFieldChunkSamples;
    const size_t n = static_cast<size_t>(std::min<int64_t>(kFieldChunkSamples, total - at));
    batch.Put(store_->fields(), FieldKey(id_, chunk), FieldValue(field.values.data() + at, n));
  }
  v1::Mesh next = current_;
  next.set_version(current_.version() + 1);
  next.set_has_field_samples(true);
  next.mutable_field()->mutable_uploaded();
  batch.Put(store_->meshes(), name_, EncodeMeshValue(id_, next));
  if (absl::Status st = store_->Write(&batch, limits_.sync); !st.ok()) return st;
  field_range_ = field.range();
  field_ = std::make_shared<const ScalarField>(std::move(field));
  current_ = std::move(next);
  Publish(store_->Snapshot());
  return current_;
}

absl::StatusOr<v1::Mesh> MeshState::ReplaceCubes(const CubeMesh& cubes) {
  if (kind_ != v1::MESH_KIND_CUBES) {
    return absl::FailedPreconditionError(
        absl::StrCat("mesh '", name_, "' is a DIAMONDS mesh; UploadCubes needs a CUBES mesh"));
  }
  {
    absl::MutexLock lock(&write_mu_);
    if (absl::Status st = Usable(); !st.ok()) return st;
  }
  // The heavy part (balance, triangulate, encode) runs without the lock.
  absl::StatusOr<CubesBuild> b = BuildCubes(d_, N_, cubes, limits_);
  if (!b.ok()) return b.status();
  absl::MutexLock lock(&write_mu_);
  if (absl::Status st = Usable(); !st.ok()) return st;
  rocksdb::WriteBatch batch;
  for (auto* cf : {store_->cubes(), store_->diamonds(), store_->simplices()}) {
    batch.DeleteRange(cf, MeshPrefix(id_), MeshEnd(id_));
  }
  if (absl::Status st = PutCubes(*store_, batch, id_, d_, N_, b->tree->ToMesh().cubes); !st.ok()) {
    return st;
  }
  PutRecordsAndExplicit(batch, b->records);
  v1::Mesh next = current_;
  next.set_version(current_.version() + 1);
  v1::MeshCounts* counts = next.mutable_counts();
  counts->set_cubes(b->tree->size());
  counts->set_diamonds(b->records.size());
  counts->set_refined_diamonds(0);
  counts->set_simplices(b->simplices);
  counts->set_vertices(b->vertices);
  batch.Put(store_->meshes(), name_, EncodeMeshValue(id_, next));
  if (absl::Status st = store_->Write(&batch, limits_.sync); !st.ok()) return st;
  tree_ = std::move(b->tree);
  explicit_records_ = stores_diamonds() ? RecordMap() : std::move(b->records);
  vertex_uses_ = std::move(b->uses);
  simplices_ = b->simplices;
  vertices_ = b->vertices;
  loaded_ = true;
  structure_bytes_ = StructureBytes();
  current_ = std::move(next);
  Publish(store_->Snapshot());
  return current_;
}

// --- Refine ---

absl::Status MeshState::CheckSimplexLimit(const Delta& delta) const {
  // Refinement only adds simplices: the count so far bounds the result below.
  const int64_t now = static_cast<int64_t>(simplices_) + delta.simplices;
  if (now < 0) return absl::OkStatus();
  return CheckCellLimit("the refinement", {static_cast<uint64_t>(now), CountEstimate::kAtLeast},
                        "simplices", limits_.max_cells);
}

absl::Status MeshState::SplitLeaf(const Cube& leaf, Delta& delta) {
  // Every cube has at least d! simplices: past max_cells / d! cubes the
  // result is over the limit, so the balancing cascade stops there.
  const uint64_t size = tree_->size();
  const uint64_t fact = FactorialOf(d_);
  const uint64_t most_cubes = limits_.max_cells / fact;
  const size_t budget = most_cubes > size ? most_cubes - size : 0;
  absl::StatusOr<CubeTree::Change> ch = tree_->Split(leaf, budget);
  if (!ch.ok()) {
    if (ch.status().code() == absl::StatusCode::kResourceExhausted) {
      return CheckCellLimit(absl::StrCat("the refinement (more than ", most_cubes, " cubes, d! = ",
                                         fact, " simplices or more each)"),
                            {SaturatingMul(most_cubes + 1, fact), CountEstimate::kAtLeast},
                            "simplices", limits_.max_cells);
    }
    return ch.status();
  }
  const PartsDelta pd = CubePartsDelta(*tree_, *ch);
  for (const DiamondPart& p : pd.removed) {
    if (--delta.parts[{p.key, p.bit}] == 0) delta.parts.erase({p.key, p.bit});
    delta.simplices -= SimplicesPerMaskBit(d_, ClassOfKey(d_, p.key));
  }
  for (const DiamondPart& p : pd.added) {
    if (++delta.parts[{p.key, p.bit}] == 0) delta.parts.erase({p.key, p.bit});
    delta.simplices += SimplicesPerMaskBit(d_, ClassOfKey(d_, p.key));
  }
  auto note = [&](const Cube& c, int sign) {
    auto& e = delta.cubes[{AnchorKey(d_, N_, c), c.level}];
    e.first = c;
    e.second += sign;
    if (e.second == 0) delta.cubes.erase({AnchorKey(d_, N_, c), c.level});
  };
  for (const Cube& c : ch->removed) note(c, -1);
  for (const Cube& c : ch->added) note(c, +1);
  delta.changes.push_back(*std::move(ch));
  return CheckSimplexLimit(delta);
}

absl::Status MeshState::MergeCube(const Cube& parent, Delta& delta) {
  absl::StatusOr<CubeTree::Change> ch = tree_->Merge(parent);
  if (!ch.ok()) return ch.status();
  const PartsDelta pd = CubePartsDelta(*tree_, *ch);
  for (const DiamondPart& p : pd.removed) {
    if (--delta.parts[{p.key, p.bit}] == 0) delta.parts.erase({p.key, p.bit});
    delta.simplices -= SimplicesPerMaskBit(d_, ClassOfKey(d_, p.key));
  }
  for (const DiamondPart& p : pd.added) {
    if (++delta.parts[{p.key, p.bit}] == 0) delta.parts.erase({p.key, p.bit});
    delta.simplices += SimplicesPerMaskBit(d_, ClassOfKey(d_, p.key));
  }
  for (const Cube& c : ch->removed) {
    auto& e = delta.cubes[{AnchorKey(d_, N_, c), c.level}];
    e.first = c;
    if (--e.second == 0) delta.cubes.erase({AnchorKey(d_, N_, c), c.level});
  }
  for (const Cube& c : ch->added) {
    auto& e = delta.cubes[{AnchorKey(d_, N_, c), c.level}];
    e.first = c;
    if (++e.second == 0) delta.cubes.erase({AnchorKey(d_, N_, c), c.level});
  }
  delta.changes.push_back(*std::move(ch));
  return absl::OkStatus();
}

absl::Status MeshState::RefineDiamond(const Point& c, Delta& delta) {
  absl::StatusOr<std::vector<Point>> done = hierarchy_->Refine(c);
  if (!done.ok()) return done.status();
  for (const Point& p : *done) {
    delta.ops.emplace_back(true, p);
    delta.simplices += SimplicesOfDiamond(d_, grid_, p);
  }
  return CheckSimplexLimit(delta);
}

absl::Status MeshState::CoarsenDiamond(const Point& c, Delta& delta) {
  if (absl::Status st = hierarchy_->Coarsen(c); !st.ok()) return st;
  delta.ops.emplace_back(false, c);
  delta.simplices -= SimplicesOfDiamond(d_, grid_, c);
  return absl::OkStatus();
}

void MeshState::Revert(Delta& delta) {
  for (auto it = delta.changes.rbegin(); it != delta.changes.rend(); ++it) tree_->Revert(*it);
  for (auto it = delta.ops.rbegin(); it != delta.ops.rend(); ++it) {
    if (it->first) {
      hierarchy_->Coarsen(it->second).IgnoreError();
    } else {
      hierarchy_->Refine(it->second).IgnoreError();
    }
  }
  delta = Delta();
}

absl::Status MeshState::ApplyOperation(const v1::RefineRequest& req, const InterruptCheck& interrupt,
                                       Delta& delta) {
  const bool cubes = kind_ == v1::MESH_KIND_CUBES;
  const int d = d_;
  int ticks = 0;
  auto tick = [&]() -> absl::Status {
    if (interrupt && (++ticks & 15) == 0) return interrupt();
    return absl::OkStatus();
  };
  // Levels: CUBES cube levels 0..N; DIAMONDS the cube level of a diamond
  // (grid - scale - 1), 0..N-1.
  const int max_level = cubes ? N_ : N_ - 1;
  const char* level_why = cubes ? "cube levels of a CUBES mesh with max_level N"
                                : "diamond levels of a DIAMONDS mesh of grid N are at most N-1";
  switch (req.operation_case()) {
    case v1::RefineRequest::kRefinePoint: {
      const v1::RefinePoint& op = req.refine_point();
      absl::StatusOr<std::array<double, kMaxDim>> x = ParsePoint(d, op.point(), "refine_point.point");
      if (!x.ok()) return x.status();
      if (absl::Status st = CheckLevel(op.level(), max_level, "refine_point.level", level_why); !st.ok()) {
        return st;
      }
      if (cubes) {
        Point cell{};
        const int64_t side = int64_t{1} << N_;
        for (int k = 0; k < d; ++k) {
          cell[k] = static_cast<uint32_t>(
              std::min<int64_t>(side - 1, static_cast<int64_t>(std::floor((*x)[k] * side))));
        }
        for (;;) {
          const Cube leaf = tree_->Locate(cell);
          if (leaf.level >= op.level()) break;
          if (absl::Status st = SplitLeaf(leaf, delta); !st.ok()) return st;
          if (absl::Status st = tick(); !st.ok()) return st;
        }
      } else {
        for (;;) {
          const Point c = hierarchy_->LocateLeaf(*x);
          const Diamond dm = *Diamond::FromCentre(d, grid_, c);
          if (dm.cube_level() >= op.level()) break;
          if (absl::Status st = RefineDiamond(c, delta); !st.ok()) return st;
          if (absl::Status st = tick(); !st.ok()) return st;
        }
      }
      return absl::OkStatus();
    }
    case v1::RefineRequest::kRefineDiamond:
    case v1::RefineRequest::kCoarsenDiamond: {
      const bool refine = req.operation_case() == v1::RefineRequest::kRefineDiamond;
      const std::string field = refine ? "refine_diamond.centre" : "coarsen_diamond.centre";
      absl::StatusOr<Point> c =
          ParseCentre(d, grid_, (refine ? req.refine_diamond() : req.coarsen_diamond()).centre(), field);
      if (!c.ok()) return c.status();
      const auto dm = Diamond::FromCentre(d, grid_, *c);
      if (!dm) {
        return BadArg(field, absl::StrCat(PointString(d, *c), " is not the centre of a diamond of the grid ",
                                          grid_));
      }
      if (!cubes) return refine ? RefineDiamond(*c, delta) : CoarsenDiamond(*c, delta);
      if (dm->cls() != 0) {
        return BadArg(field, absl::StrCat(PointString(d, *c), " is the centre of a class-", dm->cls(),
                                          " diamond; a CUBES mesh accepts only cube centres"));
      }
      Cube cube{dm->cube_level(), {}};
      for (int k = 0; k < d; ++k) cube.pos[k] = (*c)[k] >> (dm->scale() + 1);
      if (cube.level >= N_) {
        if (refine) {
          return BadArg(field, absl::StrCat("the cube ", CubeToString(d, cube),
                                            " is at the maximum level ", N_, " and cannot be split"));
        }
        return absl::FailedPreconditionError(
            absl::StrCat("the cube ", CubeToString(d, cube), " has no children to merge"));
      }
      if (!refine) return MergeCube(cube, delta);
      // Split down to the cube (its ancestors first), then the cube itself;
      // nothing if it is split already.
      Point cell{};
      for (int k = 0; k < d; ++k) cell[k] = cube.pos[k] << (N_ - cube.level);
      for (;;) {
        const Cube leaf = tree_->Locate(cell);
        if (leaf.level > cube.level) break;
        if (absl::Status st = SplitLeaf(leaf, delta); !st.ok()) return st;
        if (leaf.level == cube.level) break;
        if (absl::Status st = tick(); !st.ok()) return st;
      }
      return absl::OkStatus();
    }
    case v1::RefineRequest::kRefineBox:
    case v1::RefineRequest::kRefineToError: {
      const bool to_error = req.operation_case() == v1::RefineRequest::kRefineToError;
      UnitBox box = WholeDomain(d);
      int level = 0;
      double eps = 0;
      if (to_error) {
        const v1::RefineToError& op = req.refine_to_error();
        if (!std::isfinite(op.epsilon()) || op.epsilon() < 0) {
          return BadArg("refine_to_error.epsilon", absl::StrCat(op.epsilon(), " is not a finite number >= 0"));
        }
        if (!field_) {
          return absl::FailedPreconditionError(absl::StrCat(
              "mesh '", name_, "' has no field samples; refine_to_error needs a field"));
        }
        eps = op.relative() ? op.epsilon() * field_range_.span() : op.epsilon();
        if (op.has_box() && HasBox(op.box())) {
          absl::StatusOr<UnitBox> b = ParseBox(d, op.box(), "refine_to_error.box");
          if (!b.ok()) return b.status();
          box = *b;
        }
      } else {
        const v1::RefineBox& op = req.refine_box();
        if (!op.has_box()) return BadArg("refine_box.box", "is required");
        absl::StatusOr<UnitBox> b = ParseBox(d, op.box(), "refine_box.box");
        if (!b.ok()) return b.status();
        box = *b;
        if (absl::Status st = CheckLevel(op.level(), max_level, "refine_box.level", level_why); !st.ok()) {
          return st;
        }
        level = op.level();
        const uint64_t lower = cubes ? CubesBoxLowerBound(d, box, level)
                                     : DiamondsBoxLowerBound(d, box, level);
        if (absl::Status st = CheckCellLimit(absl::StrCat("refine_box to level ", level),
                                             {lower, CountEstimate::kAtLeast}, "simplices",
                                             limits_.max_cells);
            !st.ok()) {
          return st;
        }
      }
      if (cubes) {
        Point lo{}, hi{};
        const double scale = std::ldexp(1.0, grid_);
        for (int k = 0; k < d; ++k) {
          lo[k] = static_cast<uint32_t>(std::floor(box.lo[k] * scale));
          hi[k] = static_cast<uint32_t>(std::ceil(box.hi[k] * scale));
        }
        std::vector<Cube> work = tree_->LeavesInBox(lo, hi);
        while (!work.empty()) {
          const Cube c = work.back();
          work.pop_back();
          if (!tree_->IsLeaf(c) || c.level >= N_ || !CubeMeets(d, N_, box, c)) continue;
          if (to_error ? CubeError(*field_, N_, c, eps) <= eps : c.level >= level) continue;
          if (absl::Status st = SplitLeaf(c, delta); !st.ok()) return st;
          const auto& added = delta.changes.back().added;
          work.insert(work.end(), added.begin(), added.end());
          if (absl::Status st = tick(); !st.ok()) return st;
        }
      } else {
        absl::StatusOr<std::vector<uint64_t>> keys = AllRecordKeys();
        if (!keys.ok()) return keys.status();
        std::vector<Point> work;
        work.reserve(keys->size());
        for (uint64_t key : *keys) work.push_back(CentreOfKey(d, key));
        // The callbacks run inside this call, write_mu_ held; the analysis
        // cannot follow them through the template, hence NO_..._ANALYSIS.
        return RefineLeavesWhile(
            d, grid_, work,
            [&](const Point& c) ABSL_NO_THREAD_SAFETY_ANALYSIS {
              return hierarchy_->IsRefined(c);
            },
            [&](const Diamond& dm) ABSL_NO_THREAD_SAFETY_ANALYSIS {
              if (dm.cls() == d - 1 && dm.scale() == 0) return false;  // finest
              if (!DiamondMeets(d, grid_, box, dm)) return false;
              return to_error ? DiamondError(*field_, N_, dm, eps) > eps : dm.cube_level() < level;
            },
            [&](const Point& c, const auto& on_refined) ABSL_NO_THREAD_SAFETY_ANALYSIS {
              const size_t before = delta.ops.size();
              if (absl::Status st = RefineDiamond(c, delta); !st.ok()) return st;
              for (size_t i = before; i < delta.ops.size(); ++i) {
                on_refined(*Diamond::FromCentre(d, grid_, delta.ops[i].second));
              }
              return tick();
            });
      }
      return absl::OkStatus();
    }
    case v1::RefineRequest::OPERATION_NOT_SET:
      break;
  }
  return BadArg("operation",
                "no operation set; set one of refine_point, refine_diamond, coarsen_diamond, "
                "refine_box, refine_to_error");
}

absl::StatusOr<std::vector<RecordChange>> MeshState::CollectChanges(const Delta& delta,
                                                                   RecordPages* pages) const {
  const int d = d_;
  std::vector<uint64_t> keys;
  if (kind_ == v1::MESH_KIND_CUBES) {
    for (const auto& [part, net] : delta.parts) keys.push_back(part.first);
  } else {
    for (const auto& [refined, p] : delta.ops) {
      keys.push_back(CentreKey(d, p));
      for (const Point& child : Diamond::FromCentre(d, grid_, p)->Children()) {
        keys.push_back(CentreKey(d, child));
      }
    }
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  std::vector<RecordChange> changes;
  if (absl::Status st = ReadRecords(keys, &changes, pages); !st.ok()) return st;
  auto change_of = [&](uint64_t key) -> RecordChange& {
    return changes[std::lower_bound(keys.begin(), keys.end(), key) - keys.begin()];
  };
  if (kind_ == v1::MESH_KIND_CUBES) {
    for (const auto& [part, net] : delta.parts) {
      RecordChange& rc = change_of(part.first);
      if (net == 1 && !TestMaskBit(rc.old_mask.data(), part.second)) {
        SetMaskBit(rc.new_mask.data(), part.second);
      } else if (net == -1 && TestMaskBit(rc.old_mask.data(), part.second)) {
        ClearMaskBit(rc.new_mask.data(), part.second);
      } else {
        return absl::InternalError(absl::StrCat("inconsistent part change at key ", part.first,
                                                " bit ", part.second));
      }
    }
  } else {
    for (RecordChange& rc : changes) {
      rc.new_mask = hierarchy_->MaskOf(CentreOfKey(d, rc.key));
    }
  }
  if (commit_hook_) commit_hook_(changes);
  std::erase_if(changes, [](const RecordChange& rc) { return rc.old_mask == rc.new_mask; });
  std::sort(changes.begin(), changes.end(),
            [](const RecordChange& a, const RecordChange& b) { return a.key < b.key; });
  return changes;
}

absl::Status MeshState::CheckChange(const ExpandedChange& change) const {
  const int d = d_;
  const uint64_t n_removed = change.removed.size() / (d + 1);
  const uint64_t n_added = change.added.size() / (d + 1);
  // Never store a mesh that fails its own invariants (a wrong delta would
  // persist and break every later change): O(delta), before anything else.
  if (absl::Status st = CheckSimplexDelta(d, grid_, change.removed.data(), n_removed,
                                          change.added.data(), n_added);
      !st.ok()) {
    return absl::InternalError(absl::StrCat("mesh '", name_, "': refusing to commit version ",
                                            current_.version() + 1, ": ", std::string(st.message())));
  }
  if (n_added > n_removed) {
    return CheckCellLimit("the change", {simplices_ - n_removed + n_added, CountEstimate::kExact},
                          "simplices", limits_.max_cells);
  }
  return absl::OkStatus();
}

absl::StatusOr<uint64_t> MeshState::VerticesAfter(const ExpandedChange& change,
                                                  VertexDelta* uses) const {
  if (kind_ != v1::MESH_KIND_CUBES) return (uint64_t{1} << d_) + hierarchy_->num_refined();
  for (uint64_t p : change.removed) --(*uses)[p];
  for (uint64_t p : change.added) ++(*uses)[p];
  int64_t v = static_cast<int64_t>(vertices_);
  for (const auto& [p, dv] : *uses) {
    auto it = vertex_uses_.find(p);
    const int64_t old = it == vertex_uses_.end() ? 0 : it->second;
    const int64_t now = old + dv;
    if (now < 0) return absl::InternalError("inconsistent vertex uses");
    v += (old == 0 && now > 0) - (old > 0 && now == 0);
  }
  return static_cast<uint64_t>(v);
}

absl::StatusOr<RefineAnswer> MeshState::Commit(Delta& delta, const InterruptCheck& interrupt) {
  RefineAnswer answer;
  answer.dim = d_;
  answer.grid = grid_;
  answer.field_level = N_;
  RecordPages pages;
  absl::StatusOr<std::vector<RecordChange>> changes = CollectChanges(delta, &pages);
  if (!changes.ok()) return changes.status();
  if (changes->empty() && delta.cubes.empty()) {
    // Nothing changed: nothing to commit (undo whatever cancelled out).
    Revert(delta);
    answer.version = current_.version();
    answer.counts = current_.counts();
    return answer;
  }
  ExpandedChange expanded = ExpandChanges(d_, grid_, *changes);
  if (absl::Status st = CheckChange(expanded); !st.ok()) return st;
  VertexDelta uses;
  absl::StatusOr<uint64_t> vertices = VerticesAfter(expanded, &uses);
  if (!vertices.ok()) return vertices.status();
  int64_t diamonds = static_cast<int64_t>(current_.counts().diamonds());
  for (const RecordChange& rc : *changes) {
    const bool now = !IsEmptyMask(rc.new_mask);
    diamonds += (now && !rc.had) - (!now && rc.had);
  }
  const uint64_t simplices =
      simplices_ - expanded.removed.size() / (d_ + 1) + expanded.added.size() / (d_ + 1);

  v1::Mesh next = current_;
  next.set_version(current_.version() + 1);
  v1::MeshCounts* counts = next.mutable_counts();
  counts->set_cubes(tree_ ? tree_->size() : 0);
  counts->set_diamonds(static_cast<uint64_t>(diamonds));
  counts->set_refined_diamonds(hierarchy_ ? hierarchy_->num_refined() : 0);
  counts->set_simplices(simplices);
  counts->set_vertices(*vertices);

  rocksdb::WriteBatch batch;
  if (stores_diamonds()) PutRecordPageChanges(*store_, batch, id_, d_, pages, *changes);
  std::vector<CubeChange> cube_changes;
  for (const auto& [code, e] : delta.cubes) cube_changes.push_back({e.first, e.second > 0});
  if (absl::Status st = PutCubeChanges(*store_, batch, id_, d_, N_, cube_changes); !st.ok()) return st;
  if (stores_explicit()) PutExplicitChanges(*store_, batch, id_, d_, expanded);
  batch.Put(store_->meshes(), name_, EncodeMeshValue(id_, next));
  if (interrupt) {
    if (absl::Status st = interrupt(); !st.ok()) return st;
  }
  if (absl::Status st = store_->Write(&batch, limits_.sync); !st.ok()) return st;

  // Committed: now the in-memory view follows.
  if (!stores_diamonds()) {
    for (const RecordChange& rc : *changes) {
      if (IsEmptyMask(rc.new_mask)) {
        explicit_records_.erase(rc.key);
      } else {
        explicit_records_[rc.key] = rc.new_mask;
      }
    }
  }
  for (const auto& [p, dv] : uses) {
    auto& n = vertex_uses_[p];
    n = static_cast<uint32_t>(static_cast<int64_t>(n) + dv);
    if (n == 0) vertex_uses_.erase(p);
  }
  simplices_ = simplices;
  vertices_ = *vertices;
  structure_bytes_ = StructureBytes();
  current_ = std::move(next);
  Publish(store_->Snapshot());
  delta = Delta();
  answer.version = current_.version();
  answer.counts = current_.counts();
  answer.changes = *std::move(changes);
  answer.expanded = std::move(expanded);
  answer.field = field_;
  return answer;
}

void MeshState::SetCommitHookForTesting(CommitHook hook) {
  absl::MutexLock lock(&write_mu_);
  commit_hook_ = std::move(hook);
}

absl::StatusOr<RefineAnswer> MeshState::Refine(const v1::RefineRequest& request,
                                               const InterruptCheck& interrupt) {
  absl::MutexLock lock(&write_mu_);
  if (absl::Status st = Usable(); !st.ok()) return st;
  if (absl::Status st = LoadStructures(/*with_field=*/true); !st.ok()) return st;
  Delta delta;
  absl::Status st = ApplyOperation(request, interrupt, delta);
  if (st.ok()) {
    absl::StatusOr<RefineAnswer> answer = Commit(delta, interrupt);
    if (answer.ok()) return answer;
    st = answer.status();
  }
  Revert(delta);
  return st;
}

}  // namespace diamesh::server
