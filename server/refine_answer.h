// The answer to one Refine request, and how it is cut into messages.
//
// An answer is one or more RefineResponse messages, none larger than
// AnswerOptions.max_bytes: the first carries the status (OK), the version
// and the counts; then come the removed parts, then the added ones, as
// expanded simplices or as diamond records (AnswerOptions.as_diamonds);
// the last message has `last` set. Every message carries the request_id
// and the version. counts_only: one message, no parts.
#ifndef DIAMESH_SERVER_REFINE_ANSWER_H_
#define DIAMESH_SERVER_REFINE_ANSWER_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "core/field/scalar_field.h"
#include "diamesh/v1/mesh_service.pb.h"
#include "server/request_parsing.h"
#include "store/mesh_writer.h"

namespace diamesh::server {

// What a committed (or empty) change did.
struct RefineAnswer {
  int dim = 0;
  int grid = 0;
  int field_level = 0;  // the mesh's N, the field's grid level
  uint64_t version = 0;
  diamesh::v1::MeshCounts counts;
  // The records that changed, sorted by key, and their expanded parts.
  std::vector<RecordChange> changes;
  ExpandedChange expanded;
  // The version's field, for the simplices' values; null without samples.
  std::shared_ptr<const ScalarField> field;

  uint64_t removed_simplices() const { return expanded.removed.size() / (dim + 1); }
  uint64_t added_simplices() const { return expanded.added.size() / (dim + 1); }
};

// Sends the answer through write (false: the receiver is gone, and so is
// the result). The messages' request_id is request_id.
bool WriteRefineAnswer(const RefineAnswer& answer, const AnswerOptions& options,
                       uint64_t request_id,
                       const std::function<bool(const diamesh::v1::RefineResponse&)>& write);

}  // namespace diamesh::server

#endif  // DIAMESH_SERVER_REFINE_ANSWER_H_
