#include "client/record_block.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "core/grid/hypercube.h"
#include "core/util/coding.h"

namespace diamesh::client {

namespace {

template <typename... Parts>
absl::Status Malformed(const Parts&... parts) {
  return absl::InvalidArgumentError(absl::StrCat(parts...));
}

}  // namespace

absl::Status DecodeRecordBlock(const v1::DiamondRecordBlock& b, DiamondRecords* out) {
  const int d = b.dim();
  if (!IsSupportedDim(d)) return Malformed("dim ", d);
  if (b.grid() < 1 || b.grid() > MaxGridLevel(d)) return Malformed("grid ", b.grid());
  out->dim = d;
  out->grid = b.grid();
  out->keys.clear();
  out->masks.clear();
  const int mb = MaskBytes(d);
  if (b.masks().size() != size_t{b.count()} * mb) {
    return Malformed(b.masks().size(), " mask bytes for ", b.count(), " records");
  }
  const auto* p = reinterpret_cast<const uint8_t*>(b.keys().data());
  const uint8_t* end = p + b.keys().size();
  uint64_t key = 0;
  out->keys.reserve(b.count());
  for (uint32_t i = 0; i < b.count(); ++i) {
    uint64_t step = 0;
    if (GetVarint64(p, end, step) != VarintResult::kOk) return Malformed("record keys end early");
    if (i > 0 && (step == 0 || step > ~key)) return Malformed("record keys not increasing");
    key = i == 0 ? step : key + step;
    out->keys.push_back(key);
  }
  if (p != end) return Malformed("bytes after the record keys");
  out->masks.assign(b.masks().begin(), b.masks().end());
  for (size_t r = 0; r < out->size(); ++r) {
    if (absl::Status st = CheckRecordShape(d, out->grid, out->keys[r], out->mask(r)); !st.ok()) {
      return Malformed(st.message());
    }
  }
  const auto n = static_cast<uint64_t>(CountSimplices(*out, 0, out->size()));
  if (n != b.simplices()) return Malformed("records of ", n, " simplices say ", b.simplices());
  return absl::OkStatus();
}

namespace {

// INVALID_ARGUMENT unless each of the n corners lies in the domain.
absl::Status CheckCorners(int d, int grid, const uint64_t* pts, size_t n) {
  const uint32_t side = uint32_t{1} << grid;
  const int bits = PointKeyBits(d);
  const uint64_t field = (uint64_t{1} << bits) - 1;
  for (size_t v = 0; v < n; ++v) {
    for (int k = 0; k < d; ++k) {
      if (((pts[v] >> (k * bits)) & field) > side) {
        return Malformed("a record's part reaches outside the domain");
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ExpandRecords(const DiamondRecords& records, std::vector<uint64_t>& buf,
                           const std::function<absl::Status(const uint64_t*, size_t)>& use,
                           SimplexLabels* labels) {
  const int d = records.dim;
  const size_t cap = std::max<size_t>(65536, MaxSimplicesPerRecord(d));
  buf.resize(cap * (d + 1));
  size_t next = 0;
  while (next < records.size()) {
    const size_t at = labels ? labels->level.size() : 0;
    if (labels) {
      labels->diamond_class.resize(at + cap);
      labels->level.resize(at + cap);
    }
    const size_t n = DecodeChunk(records, next, records.size(), buf.data(), cap,
                                 labels ? labels->diamond_class.data() + at : nullptr,
                                 labels ? labels->level.data() + at : nullptr);
    if (labels) {
      labels->diamond_class.resize(at + n);
      labels->level.resize(at + n);
    }
    if (absl::Status st = CheckCorners(d, records.grid, buf.data(), n * (d + 1)); !st.ok()) return st;
    if (absl::Status st = use(buf.data(), n); !st.ok()) return st;
  }
  return absl::OkStatus();
}

absl::Status ExpandRecordsInto(const DiamondRecords& records, std::vector<uint64_t>& out) {
  const int d = records.dim;
  const size_t at = out.size();
  const size_t n = static_cast<size_t>(CountSimplices(records, 0, records.size()));
  out.resize(at + n * (d + 1));
  size_t next = 0;
  const size_t got = DecodeChunk(records, next, records.size(), out.data() + at, n);
  absl::Status st = got == n && next == records.size()
                        ? CheckCorners(d, records.grid, out.data() + at, n * (d + 1))
                        : Malformed("the records decode to other than their count of simplices");
  if (!st.ok()) out.resize(at);
  return st;
}

}  // namespace diamesh::client
