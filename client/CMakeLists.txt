# The C++ client library for diameshd (mesh_client.h), and reading the
# diamond record blocks it receives (record_block.h).
diamesh_module(diamesh_client FILES mesh_client.h mesh_client.cc record_block.h record_block.cc
  DEPS diamesh_encoding diamesh_proto
  LIBS absl::flat_hash_map)
