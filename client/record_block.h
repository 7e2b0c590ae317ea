// Reading DiamondRecordBlock messages (docs/formats.md, "Diamond records"),
// as Extract with VERTEX_ENCODING_DIAMONDS and Refine with
// DELTA_ENCODING_DIAMONDS send them. Everything is checked before core's
// decoder sees it: a malformed block is an error naming what is wrong,
// never a crash.
#ifndef DIAMESH_CLIENT_RECORD_BLOCK_H_
#define DIAMESH_CLIENT_RECORD_BLOCK_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "absl/status/status.h"
#include "core/encoding/diamond_encoding.h"
#include "diamesh/v1/mesh_service.pb.h"

namespace diamesh::client {

// The records of b: dim and grid supported, keys increasing, the masks'
// bytes and shapes right (CheckRecordShape), and b.simplices() their count.
// INVALID_ARGUMENT naming the fault otherwise. An empty block (count 0)
// gives no records.
absl::Status DecodeRecordBlock(const v1::DiamondRecordBlock& b, DiamondRecords* out);

// Expands records with core's decoder, chunk by chunk into buf, and hands
// each chunk (n simplices, d+1 packed points each) to use. [out] labels:
// when not null, each simplex's class and level are appended, in order.
// INVALID_ARGUMENT if a decoded vertex lies outside the grid; use's error
// stops it.
absl::Status ExpandRecords(const DiamondRecords& records, std::vector<uint64_t>& buf,
                           const std::function<absl::Status(const uint64_t*, size_t)>& use,
                           SimplexLabels* labels = nullptr);

// The same, decoded in place: appends the expanded simplices to out. On
// error, out is as it was.
absl::Status ExpandRecordsInto(const DiamondRecords& records, std::vector<uint64_t>& out);

}  // namespace diamesh::client

#endif  // DIAMESH_CLIENT_RECORD_BLOCK_H_
