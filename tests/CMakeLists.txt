include(GoogleTest)
# diamesh_test(PATH): the test binary named after PATH's file (PATH.cc,
# relative to tests/, mirroring the source tree).
function(diamesh_test path)
  get_filename_component(name ${path} NAME)
  add_executable(${name} ${path}.cc ${ARGN})
  target_link_libraries(${name} PRIVATE diamesh_core GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

diamesh_test(core/grid/hypercube_test)
diamesh_test(core/bisection/diamond_test)
diamesh_test(core/bisection/triangulate_test)
diamesh_test(core/bisection/refined_diamonds_test)
diamesh_test(core/bisection/diamond_levels_test)
diamesh_test(core/util/radix_sort_test)
diamesh_test(core/util/key_numbering_test)
diamesh_test(core/cubes/balance_test)
diamesh_test(core/cubes/size_estimate_test)
diamesh_test(core/encoding/diamond_encoding_test)
diamesh_test(core/field/field_interpolation_test)
# I/O and CLI tests: named "<binary>.<Suite>.<Test>" so that
# `ctest -R 'format|vtu|cli'` selects them.
foreach(t line_reader_test cubes_format_test simplices_format_test vtu_writer_test)
  add_executable(${t} core/io/${t}.cc)
  target_link_libraries(${t} PRIVATE diamesh_core GTest::gtest_main GTest::gmock)
  gtest_discover_tests(${t} TEST_PREFIX "${t}." DISCOVERY_TIMEOUT 60)
endforeach()
add_executable(cli_test cli/cli_test.cc)
target_link_libraries(cli_test PRIVATE GTest::gtest_main GTest::gmock)
target_compile_definitions(cli_test PRIVATE DIAMESH_CLI="$<TARGET_FILE:diamesh>"
  DIAMESHD_BINARY="$<TARGET_FILE:diameshd>" DIAMESH_PROJECT_VERSION="${PROJECT_VERSION}"
  DIAMESH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DIAMESH_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data")
add_dependencies(cli_test diamesh diameshd)
gtest_discover_tests(cli_test TEST_PREFIX "cli_test." DISCOVERY_TIMEOUT 60)
diamesh_test(core/hierarchy/diamond_hierarchy_test)
diamesh_test(core/encoding/diamond_file_test)
target_link_libraries(diamond_file_test PRIVATE GTest::gmock)
diamesh_test(core/validate/validate_test)
diamesh_test(core/orientation_test)
diamesh_test(core/grid/cube_mesh_test)
diamesh_test(core/encoding/cube_parts_test)
diamesh_test(core/finest_level_test)
diamesh_test(core/validate/delta_check_test)
# Scalar fields: readers, synthetic fields, vertex grids, interpolation error.
diamesh_test(core/field/volume_reader_test)
target_link_libraries(volume_reader_test PRIVATE GTest::gmock)
target_compile_definitions(volume_reader_test PRIVATE
  DIAMESH_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data")
diamesh_test(core/field/synthetic_fields_test)
diamesh_test(core/field/grid_sampling_test)
diamesh_test(core/adapt/interpolation_error_test)
# The Plantinga-Vegter baseline Sigma_p and marching-simplices isosurfaces.
diamesh_test(core/baseline/plantinga_vegter_test)
diamesh_test(core/surface/isosurface_test)
diamesh_test(core/surface/axis_slice_test)
# The paper's Table 1 as a library (experiment/), on synthetic fields.
diamesh_test(experiment/table1_test)
target_link_libraries(table1_test PRIVATE diamesh_experiment)
# Service tests: a real diameshd (server/) on a free loopback port, through
# the client library (client/mesh_client.h) and the CLI.
if(TARGET diameshd)
  set(DIAMESHD_PATH "$<TARGET_FILE:diameshd>")
else()
  set(DIAMESHD_PATH "${CMAKE_BINARY_DIR}/bin/diameshd")
  message(WARNING "no diameshd target: the service tests will fail until server/ builds it")
endif()
foreach(t service_test crash_recovery_test concurrency_test)
  add_executable(${t} server/${t}.cc)
  target_link_libraries(${t} PRIVATE diamesh_client diamesh_core GTest::gtest_main GTest::gmock)
  target_compile_definitions(${t} PRIVATE DIAMESHD="${DIAMESHD_PATH}"
    DIAMESH_CLI="$<TARGET_FILE:diamesh>")
  if(TARGET diameshd)
    add_dependencies(${t} diameshd)
  endif()
  add_dependencies(${t} diamesh)
  # Labelled "service": ctest -L service runs just these. (The fixture
  # polls health on a fresh channel per attempt: a channel refused before
  # the server listened waited seconds to retry.)
  gtest_discover_tests(${t} TEST_PREFIX "${t}." DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT 180 LABELS service)
endforeach()
diamesh_test(core/adapt/error_refinement_test)
diamesh_test(core/adapt/epsilon_search_test)
# diameshd: storage formats, per-mesh state, and the gRPC handlers through
# a real loopback server in the test process.
add_executable(mesh_store_test store/mesh_store_test.cc)
target_link_libraries(mesh_store_test PRIVATE diamesh_store GTest::gtest_main)
gtest_discover_tests(mesh_store_test TEST_PREFIX "mesh_store_test." DISCOVERY_TIMEOUT 60)
# Cube pages: the format (store/cube_page.h) and the writer (store/cube_writer.h).
diamesh_test(store/cube_page_test)
target_link_libraries(cube_page_test PRIVATE diamesh_store)
diamesh_test(store/cube_writer_test)
target_link_libraries(cube_writer_test PRIVATE diamesh_store)
# The client library against fake servers (the generated service base).
add_executable(refine_session_test client/refine_session_test.cc)
target_link_libraries(refine_session_test PRIVATE diamesh_client GTest::gtest_main)
gtest_discover_tests(refine_session_test TEST_PREFIX "refine_session_test." DISCOVERY_TIMEOUT 60)
add_executable(record_block_test client/record_block_test.cc)
target_link_libraries(record_block_test PRIVATE diamesh_client diamesh_hierarchy GTest::gtest_main)
gtest_discover_tests(record_block_test TEST_PREFIX "record_block_test." DISCOVERY_TIMEOUT 60)
foreach(t mesh_state_test mesh_service_test)
  add_executable(${t} server/${t}.cc)
  target_link_libraries(${t} PRIVATE diamesh_server diamesh_client GTest::gtest_main)
  gtest_discover_tests(${t} TEST_PREFIX "${t}." DISCOVERY_TIMEOUT 60)
endforeach()

# The CLI's file access (cli/file_io).
add_executable(file_io_test cli/file_io_test.cc)
target_link_libraries(file_io_test PRIVATE diamesh_cli_common GTest::gtest_main GTest::gmock)
gtest_discover_tests(file_io_test TEST_PREFIX "file_io_test." DISCOVERY_TIMEOUT 60)
add_executable(progress_test cli/progress_test.cc)
target_link_libraries(progress_test PRIVATE diamesh_cli_common GTest::gtest_main GTest::gmock)
gtest_discover_tests(progress_test TEST_PREFIX "progress_test." DISCOVERY_TIMEOUT 60)

# The .vtu files read back by VTK (ParaView's reader and Integrate Variables)
# and meshio, with Debian's python3 (python3-vtk9, python3-meshio); skipped,
# saying so, where VTK is missing.
add_test(NAME vtu_readers_test
         COMMAND ${DIAMESH_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli/vtu_readers_test.py
                 $<TARGET_FILE:diamesh> ${CMAKE_CURRENT_BINARY_DIR}/vtu_readers)
set_tests_properties(vtu_readers_test PROPERTIES SKIP_RETURN_CODE 77)

# The layering check (cmake/check_layers.cmake) on a fixture with one upward
# include and one include of a header of no module: it must name both.
add_test(NAME layering_test
         COMMAND ${CMAKE_COMMAND} -DLAYERS=${CMAKE_CURRENT_SOURCE_DIR}/layering/layers.cmake
                 -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/layering
                 -P ${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake)
set_tests_properties(layering_test PROPERTIES PASS_REGULAR_EXPRESSION
  "low/low.h: includes high/high.h of high, but low may include only itself and the modules below it \\(none\\).*high/high.h: includes orphan/orphan.h, which belongs to no module")

# The lock annotations (ABSL_GUARDED_BY, ...) checked by clang's analysis;
# skipped, saying so, without clang++-14.
add_test(NAME thread_safety_test
         COMMAND ${DIAMESH_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/check-thread-safety.py
                 ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR}/server/mesh_state.cc
                 ${PROJECT_SOURCE_DIR}/server/mesh_service.cc)
set_tests_properties(thread_safety_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# The Python extension under python3, which is not sanitized, in a
# sanitizer build: the runtimes are preloaded, and CPython's own
# allocations are not leaks. Empty otherwise.
set(sanitized_python_env "")
if(DIAMESH_SANITIZE AND DIAMESH_PYTHON)
  foreach(lib asan ubsan)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=lib${lib}.so
                    OUTPUT_VARIABLE ${lib}_path OUTPUT_STRIP_TRAILING_WHITESPACE)
  endforeach()
  set(sanitized_python_env "LD_PRELOAD=${asan_path}:${ubsan_path};ASAN_OPTIONS=detect_leaks=0")
endif()

# Packaging: README.md's quick-start blocks run twice in a row as scripts,
# and `cmake --install` into a scratch prefix.
add_test(NAME readme_quick_start_test
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/packaging/readme_quick_start_test.sh
                 ${PROJECT_SOURCE_DIR}/README.md ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                 ${CMAKE_CURRENT_BINARY_DIR}/readme_quick_start)
set_tests_properties(readme_quick_start_test PROPERTIES TIMEOUT 300
                     ENVIRONMENT "${sanitized_python_env}")
add_test(NAME install_test
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/packaging/install_test.sh
                 ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/install_prefix)
set_tests_properties(install_test PROPERTIES ENVIRONMENT "${sanitized_python_env}")

# The Python package's pytest suites (python/tests), with Debian's python3
# and the package from the build tree; the client and example tests start
# a diameshd.
if(DIAMESH_PYTHON)
  set(python_env "PYTHONPATH=${CMAKE_BINARY_DIR}/python;${sanitized_python_env}")
  foreach(suite offline bad_input client examples)
    add_test(NAME python_${suite}_test
             COMMAND ${DIAMESH_SYSTEM_PYTHON} -m pytest -q -p no:cacheprovider
                     ${PROJECT_SOURCE_DIR}/python/tests/test_${suite}.py)
    set_tests_properties(python_${suite}_test PROPERTIES
      ENVIRONMENT "${python_env};DIAMESHD=$<TARGET_FILE:diameshd>"
      LABELS python)
  endforeach()
endif()
