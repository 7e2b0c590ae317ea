# The C++ client library for diameshd (mesh_client.h).
diamesh_module(diamesh_client FILES mesh_client.h mesh_client.cc
  DEPS diamesh_encoding diamesh_proto
  LIBS absl::flat_hash_map)
