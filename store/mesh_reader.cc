#include "store/mesh_reader.h"

#include <algorithm>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "core/adapt/error_refinement.h"
#include "core/field/field_interpolation.h"
#include "core/hierarchy/diamond_hierarchy.h"
#include "core/util/coding.h"
#include "store/cube_page.h"
#include "store/storage_keys.h"

namespace diamesh::server {

float FieldSampler::At(uint64_t packed) const {
  return static_cast<float>(FieldAtGridPoint(*f_, field_level_, grid_, UnpackPoint(f_->dim, packed)));
}

namespace {

// The D coordinates of each of the verts packed points (D fixed: the
// compiler unrolls the inner loop).
template <int D>
void UnpackCoords(const uint64_t* packed, size_t verts, uint32_t* c) {
  constexpr int kBits = PointKeyBits(D);
  constexpr uint64_t kField = (uint64_t{1} << kBits) - 1;
  for (size_t v = 0; v < verts; ++v) {
    const uint64_t key = packed[v];
    for (int k = 0; k < D; ++k) c[k] = static_cast<uint32_t>((key >> (k * kBits)) & kField);
    c += D;
  }
}

void AppendCoords(int d, const uint64_t* packed, size_t verts, diamesh::v1::Simplices* out) {
  auto* coords = out->mutable_coords();
  const int add = static_cast<int>(verts * d);
  coords->Reserve(coords->size() + add);
  uint32_t* c = coords->AddNAlreadyReserved(add);  // no zero fill
  switch (d) {
    case 2: return UnpackCoords<2>(packed, verts, c);
    case 3: return UnpackCoords<3>(packed, verts, c);
    case 4: return UnpackCoords<4>(packed, verts, c);
    case 5: return UnpackCoords<5>(packed, verts, c);
    default: return UnpackCoords<6>(packed, verts, c);
  }
}

}  // namespace

void AppendSimplices(int d, const uint64_t* packed, size_t n, const FieldSampler* sampler,
                     diamesh::v1::Simplices* out, VertexForm form) {
  const size_t verts = n * (d + 1);
  if (form == VertexForm::kPacked) {
    auto* pv = out->mutable_packed_vertices();
    pv->Reserve(pv->size() + static_cast<int>(verts));
    std::memcpy(pv->AddNAlreadyReserved(static_cast<int>(verts)), packed, verts * 8);
  } else {
    AppendCoords(d, packed, verts, out);
  }
  if (sampler) {
    auto* values = out->mutable_values();
    values->Reserve(values->size() + static_cast<int>(verts));
    float* f = values->AddNAlreadyReserved(static_cast<int>(verts));
    for (size_t v = 0; v < verts; ++v) f[v] = sampler->At(packed[v]);
  }
}

SimplexChunker::SimplexChunker(int d, int grid, size_t chunk, const FieldSampler* sampler,
                               VertexForm form, Emit emit)
    : d_(d), grid_(grid), chunk_(std::max<size_t>(chunk, 1)), sampler_(sampler), form_(form),
      emit_(std::move(emit)) {
  msg_.set_dim(d_);
  msg_.set_grid(grid_);
  const int verts = static_cast<int>(chunk_ * (d_ + 1));
  if (form_ == VertexForm::kPacked) {
    msg_.mutable_packed_vertices()->Reserve(verts);
  } else {
    msg_.mutable_coords()->Reserve(verts * d_);
  }
  if (sampler_) msg_.mutable_values()->Reserve(verts);
}

absl::Status SimplexChunker::Flush() {
  if (unlabelled_in_msg_) {
    msg_.mutable_levels()->clear();
    msg_.mutable_diamond_classes()->clear();
  }
  if (!emit_(msg_)) return absl::CancelledError("the client went away");
  msg_.mutable_coords()->Clear();
  msg_.mutable_packed_vertices()->Clear();
  msg_.mutable_values()->Clear();
  msg_.mutable_levels()->clear();
  msg_.mutable_diamond_classes()->clear();
  in_msg_ = 0;
  unlabelled_in_msg_ = false;
  return absl::OkStatus();
}

absl::Status SimplexChunker::AddRecords(const DiamondRecords& block) {
  const size_t cap = std::max<size_t>(65536, MaxSimplicesPerRecord(d_));
  decoded_.resize(cap * (d_ + 1));
  decoded_levels_.resize(cap);
  decoded_classes_.resize(cap);
  size_t next = 0;
  while (next < block.size()) {
    const size_t n = DecodeChunk(block, next, block.size(), decoded_.data(), cap,
                                 decoded_classes_.data(), decoded_levels_.data());
    if (absl::Status st = Add(decoded_.data(), decoded_levels_.data(), decoded_classes_.data(), n);
        !st.ok()) {
      return st;
    }
  }
  return absl::OkStatus();
}

absl::Status SimplexChunker::AddSimplices(const uint64_t* packed, size_t n) {
  return Add(packed, nullptr, nullptr, n);
}

absl::Status SimplexChunker::Add(const uint64_t* packed, const uint8_t* levels,
                                 const uint8_t* classes, size_t n) {
  while (n > 0) {
    const size_t m = std::min(n, chunk_ - in_msg_);
    AppendSimplices(d_, packed, m, sampler_, &msg_, form_);
    if (levels) {
      msg_.mutable_levels()->append(reinterpret_cast<const char*>(levels), m);
      msg_.mutable_diamond_classes()->append(reinterpret_cast<const char*>(classes), m);
      levels += m;
      classes += m;
    } else {
      unlabelled_in_msg_ = true;
    }
    in_msg_ += m;
    total_ += m;
    packed += m * (d_ + 1);
    n -= m;
    if (in_msg_ == chunk_) {
      if (absl::Status st = Flush(); !st.ok()) return st;
    }
  }
  return absl::OkStatus();
}

absl::Status SimplexChunker::Finish() {
  if (in_msg_ > 0) return Flush();
  return absl::OkStatus();
}

DiamondChunker::DiamondChunker(int d, int grid, size_t chunk, size_t max_bytes, Emit emit)
    : d_(d), chunk_(std::max<size_t>(chunk, 1)), max_bytes_(max_bytes), emit_(std::move(emit)) {
  msg_.set_dim(d);
  msg_.set_grid(grid);
}

absl::Status DiamondChunker::AddRecords(const DiamondRecords& block) {
  const int mb = MaskBytes(d_);
  for (size_t r = 0; r < block.size(); ++r) {
    const uint64_t simplices = static_cast<uint64_t>(CountSimplices(block, r, r + 1));
    // At most 10 bytes of key, and the mask.
    const size_t bytes = msg_.keys().size() + msg_.masks().size() + 10 + mb;
    if (msg_.count() > 0 && (in_msg_ + simplices > chunk_ || bytes > max_bytes_)) {
      if (absl::Status st = Flush(); !st.ok()) return st;
    }
    const uint64_t key = block.keys[r];
    PutVarint64(*msg_.mutable_keys(), msg_.count() == 0 ? key : key - last_key_);
    msg_.mutable_masks()->append(reinterpret_cast<const char*>(block.mask(r)), mb);
    msg_.set_count(msg_.count() + 1);
    last_key_ = key;
    in_msg_ += simplices;
    total_ += simplices;
  }
  return absl::OkStatus();
}

absl::Status DiamondChunker::AddSimplices(const uint64_t*, size_t) {
  return absl::InternalError("the DIAMONDS encoding carries diamond records, not simplices");
}

absl::Status DiamondChunker::Flush() {
  msg_.set_simplices(in_msg_);
  if (!emit_(msg_)) return absl::CancelledError("the client went away");
  msg_.clear_keys();
  msg_.clear_masks();
  msg_.set_count(0);
  in_msg_ = 0;
  return absl::OkStatus();
}

absl::Status DiamondChunker::Finish() {
  if (msg_.count() > 0) return Flush();
  return absl::OkStatus();
}

namespace {

// The key ranges [lower, upper) of a mesh's entries in a CF whose keys are
// mesh id | CentreKey | ...: the whole mesh, or the Morton blocks of box.
// page_shift > 0: the keys are pages (CentreKeys with that many low bits
// zero) and the ranges are widened to whole pages, and merged.
std::vector<std::pair<std::string, std::string>> ScanRanges(uint32_t id, int d,
                                                            const std::optional<GridBox>& box,
                                                            int page_shift) {
  std::vector<std::pair<std::string, std::string>> out;
  if (!box) {
    out.emplace_back(MeshPrefix(id), MeshEnd(id));
    return out;
  }
  const uint64_t low = (uint64_t{1} << page_shift) - 1;
  std::vector<std::pair<uint64_t, uint64_t>> ranges;
  for (auto [first, last] : MortonRangesForBox(d, box->lo, box->hi)) {
    first &= ~low;
    last |= low;
    if (!ranges.empty() &&
        (ranges.back().second == UINT64_MAX || first <= ranges.back().second + 1)) {
      ranges.back().second = std::max(ranges.back().second, last);
    } else {
      ranges.emplace_back(first, last);
    }
  }
  for (const auto& [first, last] : ranges) {
    out.emplace_back(DiamondKey(id, first),
                     last == UINT64_MAX ? MeshEnd(id) : DiamondKey(id, last + 1));
  }
  return out;
}

constexpr size_t kRecordBlock = 4096;

// The scan every reader shares: the entries of mesh id in cf, in key
// order, over the ranges of box or the whole mesh (page_shift as for
// ScanRanges; without pages, only the keys whose centre is in box). Checks
// each key's size (DATA_LOSS naming `what`); visit(key, centre key or page,
// value) returns OK to go on.
template <typename Visit>
absl::Status ScanMesh(const MeshStore& store, rocksdb::ColumnFamilyHandle* cf,
                      const rocksdb::Snapshot* snap, uint32_t id, int d, size_t key_size,
                      const char* what, const std::optional<GridBox>& box, int page_shift,
                      Visit&& visit) {
  for (const auto& [lo, hi] : ScanRanges(id, d, box, page_shift)) {
    RangeIterator it(store.db(), cf, snap, lo, hi);
    for (; it.Valid(); it.Next()) {
      const rocksdb::Slice k = it.key();
      if (k.size() != key_size) {
        return absl::DataLossError(absl::StrCat("corrupt record: ", what, " key size"));
      }
      const uint64_t centre = DiamondKeyCentre(k.data());
      if (box && page_shift == 0 && !box->Contains(d, CentreOfKey(d, centre))) continue;
      const rocksdb::Slice v = it.value();
      if (absl::Status st = visit(std::string_view(k.data(), k.size()), centre,
                                  std::string_view(v.data(), v.size()));
          !st.ok()) {
        return st;
      }
    }
    if (absl::Status st = it.status(); !st.ok()) return st;
  }
  return absl::OkStatus();
}

// ScanMesh for the extractions: add(centre or page, value) puts an entry in
// the caller's batch; whenever full() says so, and at the end, flush()
// passes the batch on, then interrupt (if any) may stop the scan.
template <typename Add, typename Full, typename Flush>
absl::Status ScanInBatches(const MeshStore& store, rocksdb::ColumnFamilyHandle* cf,
                           const rocksdb::Snapshot* snap, uint32_t id, int d, size_t key_size,
                           const char* what, const std::optional<GridBox>& box, int page_shift,
                           const InterruptCheck& interrupt, Add&& add, Full&& full,
                           Flush&& flush) {
  auto pass_on = [&]() -> absl::Status {
    if (absl::Status st = flush(); !st.ok()) return st;
    return interrupt ? interrupt() : absl::OkStatus();
  };
  absl::Status st = ScanMesh(store, cf, snap, id, d, key_size, what, box, page_shift,
                             [&](std::string_view, uint64_t key, std::string_view value) {
                               if (absl::Status a = add(key, value); !a.ok()) return a;
                               return full() ? pass_on() : absl::OkStatus();
                             });
  if (!st.ok()) return st;
  return pass_on();
}

// Decodes a page of diamond records and appends those centred in box (all
// without a box) to keys and masks.
absl::Status AppendPage(int d, int grid, uint64_t page, std::string_view value,
                        const std::optional<GridBox>& box, std::vector<uint64_t>& keys,
                        std::vector<uint8_t>& masks) {
  const size_t first = keys.size();
  if (absl::Status st = DecodeDiamondPage(d, grid, page, value, keys, masks); !st.ok()) {
    return st;
  }
  if (!box) return absl::OkStatus();
  const int mb = MaskBytes(d);
  size_t kept = first;
  for (size_t i = first; i < keys.size(); ++i) {
    if (!box->Contains(d, CentreOfKey(d, keys[i]))) continue;
    if (kept != i) {
      keys[kept] = keys[i];
      std::memmove(masks.data() + kept * mb, masks.data() + i * mb, mb);
    }
    ++kept;
  }
  keys.resize(kept);
  masks.resize(kept * mb);
  return absl::OkStatus();
}

}  // namespace

absl::Status LoadCubes(const MeshStore& store, const rocksdb::Snapshot* snap, uint32_t id,
                       int d, int max_level, CubeMesh* cubes) {
  cubes->dim = d;
  cubes->cubes.clear();
  const int p = CubePageLevels(d, max_level);
  RangeIterator it(store.db(), store.cubes(), snap, MeshPrefix(id), MeshEnd(id));
  // Pages (kCubePageKeySize) or, in a store written before them, one entry
  // per leaf (kLegacyCubeKeySize); never both.
  size_t key_size = 0;
  for (; it.Valid(); it.Next()) {
    const rocksdb::Slice k = it.key();
    const rocksdb::Slice v = it.value();
    if (key_size == 0) key_size = k.size();
    if (k.size() != key_size) {
      return absl::DataLossError(absl::StrCat("corrupt record: the cubes of mesh ", id,
                                              " mix cube pages and per-cube entries"));
    }
    if (key_size == kCubePageKeySize) {
      if (absl::Status st = DecodeCubePage(d, max_level, p, CubePageKeyPage(k.data()),
                                           std::string_view(v.data(), v.size()), cubes->cubes);
          !st.ok()) {
        return st;
      }
      continue;
    }
    if (key_size != kLegacyCubeKeySize) {
      return absl::DataLossError(
          absl::StrCat("corrupt record: cube key of ", k.size(), " bytes in mesh ", id));
    }
    Cube c;
    if (absl::Status st = DecodeLegacyCubeKey(std::string_view(k.data(), k.size()), d, max_level, &c);
        !st.ok()) {
      return st;
    }
    if (absl::Status st = CheckLegacyCubeValue(std::string_view(v.data(), v.size())); !st.ok()) {
      return st;
    }
    cubes->cubes.push_back(c);
  }
  return it.status();
}

absl::Status LoadRecords(const MeshStore& store, const rocksdb::Snapshot* snap, uint32_t id,
                         int d, int grid, RecordMap* records) {
  records->clear();
  const int mb = MaskBytes(d);
  std::vector<uint64_t> keys;
  std::vector<uint8_t> masks;
  return ScanMesh(store, store.diamonds(), snap, id, d, kDiamondKeySize, "diamond", std::nullopt,
                  DiamondPageShift(d),
                  [&](std::string_view, uint64_t page, std::string_view value) {
                    keys.clear();
                    masks.clear();
                    if (absl::Status st = DecodeDiamondPage(d, grid, page, value, keys, masks);
                        !st.ok()) {
                      return st;
                    }
                    for (size_t i = 0; i < keys.size(); ++i) {
                      records->emplace_hint(records->end(), keys[i],
                                            MaskFromBytes(d, masks.data() + i * mb));
                    }
                    return absl::OkStatus();
                  });
}

absl::Status ReadRecordPage(const MeshStore& store, const rocksdb::Snapshot* snap, uint32_t id,
                            int d, int grid, uint64_t page, DiamondRecords* out) {
  out->dim = d;
  out->grid = grid;
  out->keys.clear();
  out->masks.clear();
  rocksdb::ReadOptions ro;
  ro.snapshot = snap;
  std::string value;
  const rocksdb::Status s = store.db()->Get(ro, store.diamonds(), DiamondKey(id, page), &value);
  if (s.IsNotFound()) return absl::OkStatus();
  if (!s.ok()) return absl::InternalError(absl::StrCat("reading diamond page: ", s.ToString()));
  return DecodeDiamondPage(d, grid, page, value, out->keys, out->masks);
}

absl::Status LoadRecordsFromExplicit(const MeshStore& store, const rocksdb::Snapshot* snap,
                                     uint32_t id, int d, int grid, RecordMap* records) {
  records->clear();
  uint64_t packed[kMaxDim + 1];
  absl::Status st = ScanMesh(
      store, store.simplices(), snap, id, d, kSimplexKeySize, "simplex", std::nullopt, 0,
      [&](std::string_view k, uint64_t key, std::string_view value) {
        if (absl::Status st = DecodeSimplexValue(d, value, packed); !st.ok()) return st;
        const int bit = static_cast<uint8_t>(k[12]);
        if (bit >= MaskBits(d)) return absl::DataLossError("corrupt record: simplex key mask bit");
        Mask& m = (*records)[key];
        SetMaskBit(m.data(), bit);
        return absl::OkStatus();
      });
  if (!st.ok()) return st;
  for (const auto& [key, m] : *records) {
    if (absl::Status st = CheckDiamondMask(d, grid, key, m.data()); !st.ok()) return st;
  }
  return absl::OkStatus();
}

absl::Status LoadRecordsInBox(const MeshStore& store, const rocksdb::Snapshot* snap,
                              uint32_t id, int d, int grid, const std::optional<GridBox>& box,
                              DiamondRecords* records) {
  records->dim = d;
  records->grid = grid;
  records->keys.clear();
  records->masks.clear();
  return ScanMesh(store, store.diamonds(), snap, id, d, kDiamondKeySize, "diamond", box,
                  DiamondPageShift(d),
                  [&](std::string_view, uint64_t page, std::string_view value) {
                    return AppendPage(d, grid, page, value, box, records->keys, records->masks);
                  });
}

absl::Status LoadField(const MeshStore& store, const rocksdb::Snapshot* snap, uint32_t id,
                       int d, int N, ScalarField* field) {
  std::array<int64_t, kMaxDim> size{1, 1, 1, 1, 1, 1};
  for (int k = 0; k < d; ++k) size[k] = (int64_t{1} << N) + 1;
  absl::StatusOr<ScalarField> made = MakeScalarField(d, size);
  if (!made.ok()) return absl::DataLossError(absl::StrCat("field: ", std::string(made.status().message())));
  const int64_t total = made->SampleCount();
  std::vector<float> values;
  values.reserve(total);
  const uint32_t chunks = FieldChunks(total);
  RangeIterator it(store.db(), store.fields(), snap, MeshPrefix(id), MeshEnd(id));
  uint32_t expect = 0;
  for (; it.Valid(); it.Next()) {
    const rocksdb::Slice k = it.key();
    if (k.size() != 8 || GetFixedBE<uint32_t>(k.data() + 4) != expect || expect >= chunks) {
      return absl::DataLossError(absl::StrCat("corrupt record: field chunk ", expect, " missing"));
    }
    const size_t n = static_cast<size_t>(
        std::min<int64_t>(kFieldChunkSamples, total - int64_t{expect} * kFieldChunkSamples));
    const rocksdb::Slice v = it.value();
    if (absl::Status st = DecodeFieldValue(std::string_view(v.data(), v.size()), n, values);
        !st.ok()) {
      return st;
    }
    ++expect;
  }
  if (absl::Status st = it.status(); !st.ok()) return st;
  if (expect != chunks) {
    return absl::DataLossError(absl::StrCat("corrupt record: field has ", expect, " of ", chunks,
                                            " chunks"));
  }
  made->values = std::move(values);
  *field = *std::move(made);
  return absl::OkStatus();
}

size_t DecodePart(int d, int grid, uint64_t key, int bit, std::vector<uint64_t>& packed) {
  DiamondRecords one;
  one.dim = d;
  one.grid = grid;
  one.keys.push_back(key);
  one.masks.assign(MaskBytes(d), 0);
  SetMaskBit(one.masks.data(), bit);
  const size_t cap = MaxSimplicesPerRecord(d);
  const size_t at = packed.size();
  packed.resize(at + cap * (d + 1));
  size_t next = 0;
  const size_t n = DecodeChunk(one, next, 1, packed.data() + at, cap);
  packed.resize(at + n * (d + 1));
  return n;
}

absl::Status ExtractFromRecords(const MeshStore& store, const rocksdb::Snapshot* snap,
                                uint32_t id, int d, int grid,
                                const std::optional<GridBox>& box,
                                const InterruptCheck& interrupt, ExtractSink& out) {
  const int mask_bytes = MaskBytes(d);
  DiamondRecords block;
  block.dim = d;
  block.grid = grid;
  const size_t most = kRecordBlock + (size_t{1} << DiamondPageShift(d));
  block.keys.reserve(most);
  block.masks.reserve(most * mask_bytes);
  absl::Status st = ScanInBatches(
      store, store.diamonds(), snap, id, d, kDiamondKeySize, "diamond", box, DiamondPageShift(d),
      interrupt,
      [&](uint64_t page, std::string_view value) {
        return AppendPage(d, grid, page, value, box, block.keys, block.masks);
      },
      [&] { return block.keys.size() >= kRecordBlock; },
      [&] {
        absl::Status st = out.AddRecords(block);
        block.keys.clear();
        block.masks.clear();
        return st;
      });
  if (!st.ok()) return st;
  return out.Finish();
}

absl::Status ExtractFromExplicit(const MeshStore& store, const rocksdb::Snapshot* snap,
                                 uint32_t id, int d, int grid,
                                 const std::optional<GridBox>& box,
                                 const InterruptCheck& interrupt, ExtractSink& out) {
  const size_t cap = 16384;
  std::vector<uint64_t> buf(cap * (d + 1));
  size_t n = 0;
  const uint32_t top = uint32_t{1} << grid;
  const int bits = PointKeyBits(d);
  const uint64_t field = (uint64_t{1} << bits) - 1;
  absl::Status st = ScanInBatches(
      store, store.simplices(), snap, id, d, kSimplexKeySize, "simplex", box, 0, interrupt,
      [&](uint64_t, std::string_view value) {
        uint64_t* dst = &buf[n * (d + 1)];
        if (absl::Status st = DecodeSimplexValue(d, value, dst); !st.ok()) return st;
        for (int j = 0; j <= d; ++j) {
          uint64_t key = dst[j];
          for (int a = 0; a < d; ++a, key >>= bits) {
            if ((key & field) > top) {
              return absl::DataLossError("corrupt record: explicit simplex vertex off the grid");
            }
          }
          // Sent as is in packed_vertices, which promise zeros there.
          if (d * bits < 64 && key != 0) {
            return absl::DataLossError("corrupt record: explicit simplex vertex with stray bits");
          }
        }
        ++n;
        return absl::OkStatus();
      },
      [&] { return n == cap; },
      [&] {
        absl::Status st = out.AddSimplices(buf.data(), n);
        n = 0;
        return st;
      });
  if (!st.ok()) return st;
  return out.Finish();
}

absl::Status ExtractLevelOfDetail(const MeshStore& store, const rocksdb::Snapshot* snap,
                                  uint32_t id, int d, int grid, const ScalarField& field,
                                  double lod_error, const std::optional<GridBox>& box,
                                  const InterruptCheck& interrupt, ExtractSink& out) {
  DiamondRecords all;
  if (absl::Status st = LoadRecordsInBox(store, snap, id, d, grid, std::nullopt, &all);
      !st.ok()) {
    return st;
  }
  absl::StatusOr<DiamondHierarchy> full = DiamondHierarchy::FromRecords(all);
  if (!full.ok()) {
    return absl::DataLossError(
        absl::StrCat("the stored records are no diamond mesh: ", std::string(full.status().message())));
  }
  absl::StatusOr<DiamondHierarchy> lod = LevelOfDetail(*full, field, grid, lod_error, interrupt);
  if (!lod.ok()) return lod.status();
  DiamondRecords rec = lod->Encode();
  if (box) {
    DiamondRecords kept;
    kept.dim = d;
    kept.grid = grid;
    const int mb = MaskBytes(d);
    for (size_t r = 0; r < rec.size(); ++r) {
      if (!box->Contains(d, CentreOfKey(d, rec.keys[r]))) continue;
      kept.keys.push_back(rec.keys[r]);
      kept.masks.insert(kept.masks.end(), rec.mask(r), rec.mask(r) + mb);
    }
    rec = std::move(kept);
  }
  if (absl::Status st = out.AddRecords(rec); !st.ok()) return st;
  return out.Finish();
}

}  // namespace diamesh::server
