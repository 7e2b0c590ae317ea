# The diamesh command-line tool: file opening happens here, not in core.
# zstd and lz4 only measure compressed sizes (encode); no CMake config ships
# with the Debian packages, so find them by hand.
find_path(ZSTD_INCLUDE_DIR zstd.h REQUIRED)
find_library(ZSTD_LIBRARY NAMES zstd REQUIRED)
find_path(LZ4_INCLUDE_DIR lz4.h REQUIRED)
find_library(LZ4_LIBRARY NAMES lz4 REQUIRED)

# File access for the CLI (core reads only streams); a library so that its
# tests link it.
add_library(diamesh_file_io file_io.cc)
target_link_libraries(diamesh_file_io PUBLIC diamesh_core)

# Memory limits of the commands (resource_limits.h); a library for its tests.
add_library(diamesh_limits resource_limits.cc)
target_link_libraries(diamesh_limits PUBLIC diamesh_core absl::status absl::strings absl::str_format)

add_executable(diamesh
  main.cc
  generate_command.cc
  balance_command.cc
  triangulate_command.cc
  check_command.cc
  encode_command.cc
  decode_command.cc
  hierarchy_command.cc
  table1_command.cc
)
target_include_directories(diamesh PRIVATE ${ZSTD_INCLUDE_DIR} ${LZ4_INCLUDE_DIR})
target_link_libraries(diamesh PRIVATE diamesh_core diamesh_file_io diamesh_limits CLI11::CLI11 fmt::fmt
  ${ZSTD_LIBRARY} ${LZ4_LIBRARY})

# The client library for diameshd (mesh_client.h) and the server subcommands.
add_library(diamesh_client mesh_client.cc)
target_link_libraries(diamesh_client PUBLIC diamesh_core diamesh_proto absl::flat_hash_map)
target_sources(diamesh PRIVATE
  progress.cc server_common.cc create_command.cc upload_command.cc refine_command.cc
  extract_command.cc stats_command.cc list_command.cc delete_command.cc health_command.cc)
target_link_libraries(diamesh PRIVATE diamesh_client)
