// Parsing and checking the fields of requests, for every handler: each bad
// field is INVALID_ARGUMENT "FIELD: what is wrong" (BadArg), so that a
// client sees the same message for the same mistake in Refine and Extract.
// Checks that need the mesh's state (its kind, its store, its field) are
// the callers', made after these: a request with a bad field gets
// INVALID_ARGUMENT whatever the mesh. These need only the mesh's dimension
// and grid.
#ifndef DIAMESH_SERVER_REQUEST_PARSING_H_
#define DIAMESH_SERVER_REQUEST_PARSING_H_

#include <array>
#include <cstddef>
#include <optional>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/grid/hypercube.h"
#include "diamesh/v1/mesh_service.pb.h"
#include "store/mesh_reader.h"

namespace diamesh::server {

// INVALID_ARGUMENT "field: what".
absl::Status BadArg(const std::string& field, const std::string& what);

// "(x, y, z)".
std::string PointString(int d, const Point& p);

// A closed box of [0,1]^d.
struct UnitBox {
  std::array<double, kMaxDim> lo{}, hi{};
};
// The whole domain.
UnitBox WholeDomain(int d);

// d finite coordinates in [0, 1].
absl::StatusOr<std::array<double, kMaxDim>> ParsePoint(
    int d, const google::protobuf::RepeatedField<double>& v, const std::string& field);
// lo and hi points (ParsePoint) with lo <= hi on every axis.
absl::StatusOr<UnitBox> ParseBox(int d, const v1::Box& b, const std::string& field);
// Whether the request set a box (an unset box, or one with no values, means
// the whole domain).
bool HasBox(const v1::Box& b);
// d integer coordinates on the vertex grid, in [0, 2^grid].
absl::StatusOr<Point> ParseCentre(int d, int grid,
                                  const google::protobuf::RepeatedField<uint32_t>& v,
                                  const std::string& field);
// A level in [0, max]; why names where max comes from.
absl::Status CheckLevel(int level, int max, const std::string& field, const std::string& why);

// An ExtractRequest's choices, checked against each other.
struct ExtractPlan {
  bool from_explicit = false;  // source EXPLICIT
  bool as_diamonds = false;    // vertex_encoding DIAMONDS
  VertexForm form = VertexForm::kCoords;
  double lod_error = 0;  // > 0: a level of detail
  // The grid points of the box's diamonds' centres; nullopt: all.
  std::optional<GridBox> box;
};
absl::StatusOr<ExtractPlan> ParseExtractRequest(const v1::ExtractRequest& r, int d, int grid);

// How a Refine request's answer is sent.
struct AnswerOptions {
  bool counts_only = false;
  bool as_diamonds = false;  // delta_encoding DIAMONDS
  size_t max_bytes = 0;      // the largest message of the answer
};
inline constexpr size_t kDefaultAnswerBytes = size_t{1} << 20;
inline constexpr size_t kMinAnswerBytes = 4096;
// max_response_bytes: 0 means kDefaultAnswerBytes; below kMinAnswerBytes is
// refused; above server_limit (the gRPC send limit) it is lowered to it.
absl::StatusOr<AnswerOptions> ParseAnswerOptions(const v1::RefineRequest& r, size_t server_limit);

}  // namespace diamesh::server

#endif  // DIAMESH_SERVER_REQUEST_PARSING_H_
