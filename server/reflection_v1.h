// Server reflection as grpc.reflection.v1, next to the v1alpha service that
// gRPC's reflection plugin provides. gRPC 1.51 (Debian 12) implements only
// v1alpha, and newer clients (grpcurl, grpc_cli, Postman) ask for v1 first.
// The two protocols' messages are the same (field for field, number for
// number); only the package differs. The v1alpha implementation's class is
// not in gRPC's installed headers, so this answers v1 itself, the same way:
// from the process's generated descriptor pool, a file with all its
// dependencies, errors as ErrorResponse with NOT_FOUND.
//
// Like the v1alpha service (and grpc.health.v1), it needs no bearer token:
// it names the API, not any mesh.
#ifndef DIAMESH_SERVER_REFLECTION_V1_H_
#define DIAMESH_SERVER_REFLECTION_V1_H_

#include <grpcpp/impl/server_builder_option.h>

#include <memory>

namespace diamesh::server {

// builder.SetOption(ReflectionV1Option()) registers the v1 service on that
// builder's server; it lists every service the server has (as the v1alpha
// plugin does).
std::unique_ptr<grpc::ServerBuilderOption> ReflectionV1Option();

}  // namespace diamesh::server

#endif  // DIAMESH_SERVER_REFLECTION_V1_H_
