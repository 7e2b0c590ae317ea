# diameshd: the mesh service. diamesh_server is everything but main(), so
# that the unit tests (tests/mesh_store_test.cc, ...) link it.
# Layers, each file one concept, imports pointing down the chain:
#   core -> storage_keys (formats) -> mesh_store (RocksDB) -> mesh_reader
#   (reading at a snapshot) -> mesh_state (one mesh in memory, operations)
#   -> mesh_service (gRPC handlers; auth, request_log) -> main.
add_library(diamesh_server
  storage_keys.cc
  mesh_store.cc
  mesh_reader.cc
  mesh_state.cc
  auth.cc
  request_log.cc
  mesh_service.cc
  reflection_v1.cc
)
target_include_directories(diamesh_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(diamesh_server PUBLIC
  diamesh_core diamesh_proto RocksDB::rocksdb gRPC::grpc++
  absl::btree absl::flat_hash_map absl::str_format ZLIB::ZLIB)

add_executable(diameshd main.cc)
target_link_libraries(diameshd PRIVATE diamesh_server gRPC::grpc++_reflection CLI11::CLI11)
