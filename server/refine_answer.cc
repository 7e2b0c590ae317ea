#include "server/refine_answer.h"

#include <algorithm>
#include <optional>

#include "core/util/coding.h"

namespace diamesh::server {

namespace v1 = diamesh::v1;

namespace {

// Room for everything in a message but its parts: request_id, status,
// version, counts, last, and the two blocks' own fields. Well above their
// largest encoding (some 150 bytes).
constexpr size_t kHeaderBytes = 512;

// Fills messages one at a time: the first is the header's; each chunk of
// parts goes into a message of its own (the first chunk into the header's),
// and a message is written once the next one is needed, so that the last
// can be marked.
class AnswerWriter {
 public:
  AnswerWriter(const RefineAnswer& a, uint64_t request_id,
               const std::function<bool(const v1::RefineResponse&)>& write)
      : write_(write) {
    msg_.set_request_id(request_id);
    msg_.mutable_status()->set_code(0);
    msg_.set_version(a.version);
    *msg_.mutable_counts() = a.counts;
  }
  // A message for a chunk of `bytes` bytes into the field that has(m)
  // tells whether it is set: the current one while the chunk fits beside
  // what it holds (so that a small answer is one message), else a new one.
  template <typename Has>
  v1::RefineResponse& ForChunk(size_t bytes, size_t room, Has has) {
    if (filled_ && (has(msg_) || used_ + bytes > room)) {
      ok_ = ok_ && write_(msg_);
      const uint64_t id = msg_.request_id(), version = msg_.version();
      msg_.Clear();
      msg_.set_request_id(id);
      msg_.set_version(version);
      used_ = 0;
    }
    filled_ = true;
    used_ += bytes;
    return msg_;
  }
  // The first message, before any chunk is in it.
  v1::RefineResponse& Header() { return msg_; }
  bool ok() const { return ok_; }
  bool Finish() {
    msg_.set_last(true);
    return ok_ && write_(msg_);
  }

 private:
  const std::function<bool(const v1::RefineResponse&)>& write_;
  v1::RefineResponse msg_;
  bool filled_ = false;  // msg_ holds a chunk
  size_t used_ = 0;       // the bytes of the chunks in msg_
  bool ok_ = true;
};

// The records of the parts each change removed (removed = true) or added.
DiamondRecords PartsAsRecords(const RefineAnswer& a, bool removed) {
  DiamondRecords out;
  out.dim = a.dim;
  out.grid = a.grid;
  const int mb = MaskBytes(a.dim);
  for (const RecordChange& rc : a.changes) {
    uint8_t m[kMaxMaskBytes];
    bool any = false;
    for (int b = 0; b < mb; ++b) {
      m[b] = removed ? rc.old_mask[b] & ~rc.new_mask[b] : rc.new_mask[b] & ~rc.old_mask[b];
      any |= m[b] != 0;
    }
    if (!any) continue;
    out.keys.push_back(rc.key);
    out.masks.insert(out.masks.end(), m, m + mb);
  }
  return out;
}

}  // namespace

bool WriteRefineAnswer(const RefineAnswer& a, const AnswerOptions& o, uint64_t request_id,
                       const std::function<bool(const v1::RefineResponse&)>& write) {
  AnswerWriter out(a, request_id, write);
  if (o.counts_only) return out.Finish();
  const int d = a.dim;
  const size_t room = o.max_bytes > kHeaderBytes ? o.max_bytes - kHeaderBytes : 1;
  if (o.as_diamonds) {
    // Empty blocks say what they would hold, as the simplices do.
    for (v1::DiamondRecordBlock* b :
         {out.Header().mutable_removed_diamonds(), out.Header().mutable_added_diamonds()}) {
      b->set_dim(d);
      b->set_grid(a.grid);
    }
    for (const bool removed : {true, false}) {
      DiamondChunker chunker(d, a.grid, SIZE_MAX, room, [&](v1::DiamondRecordBlock& b) {
        v1::RefineResponse& m = out.ForChunk(b.ByteSizeLong(), room, [&](const v1::RefineResponse& r) {
          return (removed ? r.removed_diamonds() : r.added_diamonds()).count() > 0;
        });
        (removed ? m.mutable_removed_diamonds() : m.mutable_added_diamonds())->Swap(&b);
        b.set_dim(d);  // the chunker goes on with what the swap left it
        b.set_grid(a.grid);
        return out.ok();
      });
      if (!chunker.AddRecords(PartsAsRecords(a, removed)).ok() || !chunker.Finish().ok()) {
        return false;
      }
    }
    return out.Finish();
  }
  // Empty blocks say what they would hold, as a one-message answer always did.
  for (v1::Simplices* s : {out.Header().mutable_removed(), out.Header().mutable_added()}) {
    s->set_dim(d);
    s->set_grid(a.grid);
  }
  std::optional<FieldSampler> sampler;
  if (a.field) sampler.emplace(a.field.get(), a.field_level, a.grid);
  // Coordinates are at most 2^grid; a value is a float.
  const size_t per_simplex =
      (d + 1) * (d * VarintLength(uint64_t{1} << a.grid) + (sampler ? 4 : 0));
  const size_t most = std::max<size_t>(1, room / per_simplex);
  for (const bool removed : {true, false}) {
    const std::vector<uint64_t>& pts = removed ? a.expanded.removed : a.expanded.added;
    // The chunker reserves a chunk: no more than there is.
    const size_t chunk = std::clamp<size_t>(pts.size() / (d + 1), 1, most);
    SimplexChunker chunker(d, a.grid, chunk, sampler ? &*sampler : nullptr,
                           [&](v1::Simplices& s) {
                             v1::RefineResponse& m =
                                 out.ForChunk(s.ByteSizeLong(), room, [&](const v1::RefineResponse& r) {
                                   const v1::Simplices& x = removed ? r.removed() : r.added();
                                   return x.coords_size() > 0;
                                 });
                             (removed ? m.mutable_removed() : m.mutable_added())->Swap(&s);
                             s.set_dim(d);
                             s.set_grid(a.grid);
                             return out.ok();
                           });
    if (!chunker.AddSimplices(pts.data(), pts.size() / (d + 1)).ok() || !chunker.Finish().ok()) {
      return false;
    }
  }
  return out.Finish();
}

}  // namespace diamesh::server
