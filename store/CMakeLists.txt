# store: how meshes are kept in RocksDB. Keys and values (storage_keys),
# the cube pages (cube_page) and their writer (cube_writer), the database
# (mesh_store), reading one mesh at a snapshot (mesh_reader) and writing its
# records and simplices into a batch (mesh_writer).
diamesh_module(diamesh_store FILES
  storage_keys.h storage_keys.cc cube_page.h cube_page.cc cube_writer.h cube_writer.cc
  mesh_store.h mesh_store.cc mesh_reader.h mesh_reader.cc mesh_writer.h mesh_writer.cc
  DEPS diamesh_adapt diamesh_proto
  LIBS RocksDB::rocksdb absl::btree)
