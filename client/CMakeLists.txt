# The diamesh command-line tool: file opening happens here, not in core.
add_executable(diamesh
  main.cc
  file_io.cc
  generate_command.cc
  balance_command.cc
  triangulate_command.cc
  check_command.cc
)
target_link_libraries(diamesh PRIVATE diamesh_core CLI11::CLI11 fmt::fmt)
