// Bearer-token authentication of diameshd's MeshService.
//
// With a token configured (--auth-token-file), every MeshService call must
// carry the metadata `authorization: Bearer <token>`, else it fails with
// UNAUTHENTICATED. The check runs at the start of every MeshService handler
// (not as an AuthMetadataProcessor, which gRPC applies only to secure
// credentials and to every service alike): the standard health service
// (grpc.health.v1) and server reflection stay reachable without the token,
// so that load balancers and probes work.
#ifndef DIAMESH_SERVER_AUTH_H_
#define DIAMESH_SERVER_AUTH_H_

#include <string>

#include "absl/status/statusor.h"
#include <grpcpp/server_context.h>
#include <grpcpp/support/status.h>

namespace diamesh::server {

class BearerAuth {
 public:
  // An empty token disables the check.
  explicit BearerAuth(std::string token = "") : token_(std::move(token)) {}
  bool enabled() const { return !token_.empty(); }
  // OK, or UNAUTHENTICATED (missing or wrong token; the token is never
  // echoed). Compares in constant time.
  grpc::Status Check(const grpc::ServerContext& context) const;

 private:
  std::string token_;
};

// Reads a token file: its content without surrounding whitespace.
// INVALID_ARGUMENT when unreadable or empty.
absl::StatusOr<std::string> ReadTokenFile(const std::string& path);

}  // namespace diamesh::server

#endif  // DIAMESH_SERVER_AUTH_H_
