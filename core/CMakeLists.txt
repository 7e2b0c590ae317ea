# Pure computation: no gRPC, no RocksDB, files only through streams.
add_library(diamesh_core
  hypercube.cc
  cube_mesh.cc
  balance.cc
  vertex_cache.cc
  diamond.cc
  cube_template.cc
  triangulate.cc
  validate.cc
  cube_mesh_generators.cc
  diamond_encoding.cc
  diamond_hierarchy.cc
  diamond_file.cc
  cube_parts.cc
  cube_tree.cc
  delta_check.cc
  error_refinement.cc
  epsilon_search.cc
  line_reader.cc
  cubes_format.cc
  simplices_format.cc
  vtu_writer.cc
  scalar_field.cc
  volume_reader.cc
  synthetic_fields.cc
  grid_sampling.cc
  field_interpolation.cc
  interpolation_error.cc
  plantinga_vegter.cc
  isosurface.cc
  size_estimate.cc
)
target_include_directories(diamesh_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(diamesh_core PUBLIC
  absl::status absl::statusor absl::strings absl::str_format absl::flat_hash_map absl::flat_hash_set
  ZLIB::ZLIB)
