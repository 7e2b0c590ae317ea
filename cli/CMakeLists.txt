# The diamesh command line: thin commands over the libraries below. File
# access happens here, not in core.
# zstd and lz4 only measure compressed sizes (encode); no CMake config ships
# with the Debian packages, so find them by hand.
find_path(ZSTD_INCLUDE_DIR zstd.h REQUIRED)
find_library(ZSTD_LIBRARY NAMES zstd REQUIRED)
find_path(LZ4_INCLUDE_DIR lz4.h REQUIRED)
find_library(LZ4_LIBRARY NAMES lz4 REQUIRED)

# What the commands share: file access, memory limits, the command type.
diamesh_module(diamesh_cli_common FILES
  commands.h file_io.h file_io.cc resource_limits.h resource_limits.cc progress.h progress.cc
  DEPS diamesh_core
  LIBS CLI11::CLI11 absl::status absl::strings absl::str_format Threads::Threads)

# Commands that work on files.
diamesh_module(diamesh_cli_offline FILES
  offline/generate_command.cc offline/balance_command.cc offline/triangulate_command.cc
  offline/check_command.cc offline/encode_command.cc offline/decode_command.cc
  offline/hierarchy_command.cc offline/table1_command.cc
  DEPS diamesh_cli_common diamesh_experiment
  LIBS fmt::fmt ${ZSTD_LIBRARY} ${LZ4_LIBRARY})
target_include_directories(diamesh_cli_offline PRIVATE ${ZSTD_INCLUDE_DIR} ${LZ4_INCLUDE_DIR})

# Commands that talk to diameshd.
diamesh_module(diamesh_cli_remote FILES
  remote/server_commands.h remote/server_common.cc
  remote/create_command.cc remote/upload_command.cc remote/refine_command.cc
  remote/extract_command.cc remote/stats_command.cc remote/list_command.cc
  remote/delete_command.cc remote/health_command.cc
  DEPS diamesh_cli_common diamesh_client
  LIBS fmt::fmt nlohmann_json::nlohmann_json)

diamesh_module(diamesh EXECUTABLE FILES main.cc
  DEPS diamesh_cli_offline diamesh_cli_remote
  LIBS fmt::fmt diamesh_version)
