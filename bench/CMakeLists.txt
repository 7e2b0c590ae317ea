# Benchmarks. p4est (with MPI) and CGAL are optional comparisons, linked only
# into the benchmark executables: when one is missing the rest still builds
# and the benchmark prints that the comparison is skipped.

# --- p4est (p8est_balance), for balance_bench --------------------------------
# The project enables only CXX; the C++ bindings of MPI are not needed.
set(MPI_CXX_SKIP_MPICXX ON)
find_package(MPI COMPONENTS CXX QUIET)
find_path(DIAMESH_P4EST_INCLUDE_DIR p8est.h)
find_library(DIAMESH_P4EST_LIBRARY p4est)
find_library(DIAMESH_SC_LIBRARY sc)
if(MPI_CXX_FOUND AND DIAMESH_P4EST_INCLUDE_DIR AND DIAMESH_P4EST_LIBRARY
   AND DIAMESH_SC_LIBRARY)
  set(DIAMESH_HAVE_P4EST ON)
  message(STATUS "bench: p4est found (${DIAMESH_P4EST_LIBRARY}): balance_bench compares with p8est_balance")
else()
  set(DIAMESH_HAVE_P4EST OFF)
  message(WARNING "bench: p4est or MPI not found: the p4est comparison in balance_bench is SKIPPED")
endif()

# --- CGAL (Delaunay_triangulation_3), for triangulate_bench -------------------
find_package(CGAL CONFIG QUIET)
if(CGAL_FOUND AND TARGET CGAL::CGAL)
  set(DIAMESH_HAVE_CGAL ON)
  message(STATUS "bench: CGAL ${CGAL_VERSION} found: triangulate_bench compares with Delaunay_triangulation_3")
else()
  set(DIAMESH_HAVE_CGAL OFF)
  message(WARNING "bench: CGAL not found: the CGAL comparison in triangulate_bench is SKIPPED")
endif()

add_executable(balance_bench balance_bench.cc)
target_link_libraries(balance_bench PRIVATE diamesh_core absl::flat_hash_set)
if(DIAMESH_HAVE_P4EST)
  target_compile_definitions(balance_bench PRIVATE DIAMESH_HAVE_P4EST OMPI_SKIP_MPICXX)
  target_include_directories(balance_bench SYSTEM PRIVATE ${DIAMESH_P4EST_INCLUDE_DIR})
  target_link_libraries(balance_bench PRIVATE
    ${DIAMESH_P4EST_LIBRARY} ${DIAMESH_SC_LIBRARY} MPI::MPI_CXX)
endif()

add_executable(triangulate_bench triangulate_bench.cc)
target_link_libraries(triangulate_bench PRIVATE diamesh_core)
if(DIAMESH_HAVE_CGAL)
  target_compile_definitions(triangulate_bench PRIVATE DIAMESH_HAVE_CGAL)
  target_link_libraries(triangulate_bench PRIVATE CGAL::CGAL)
endif()

# Smoke runs: small sizes, a few seconds each.
add_test(NAME bench_smoke_balance_bench COMMAND balance_bench --quick)
add_test(NAME bench_smoke_triangulate_bench COMMAND triangulate_bench --quick)
set_tests_properties(bench_smoke_balance_bench bench_smoke_triangulate_bench
  PROPERTIES TIMEOUT 120 LABELS bench)

# --- encoding_bench: sizes (raw, zstd, lz4) and decoding speed ---------------
find_path(DIAMESH_ZSTD_INCLUDE_DIR zstd.h)
find_library(DIAMESH_ZSTD_LIBRARY zstd)
find_path(DIAMESH_LZ4_INCLUDE_DIR lz4.h)
find_library(DIAMESH_LZ4_LIBRARY lz4)
add_executable(encoding_bench encoding_bench.cc)
target_include_directories(encoding_bench SYSTEM PRIVATE ${DIAMESH_ZSTD_INCLUDE_DIR} ${DIAMESH_LZ4_INCLUDE_DIR})
target_link_libraries(encoding_bench PRIVATE diamesh_core ${DIAMESH_ZSTD_LIBRARY} ${DIAMESH_LZ4_LIBRARY})
add_test(NAME bench_smoke_encoding_bench COMMAND encoding_bench --quick)
set_tests_properties(bench_smoke_encoding_bench PROPERTIES TIMEOUT 120 LABELS bench)

# A benchmark that runs the diameshd next to it (so built after it), with a
# --quick smoke test under the label bench. ARGN: more libraries.
function(diamesh_server_bench name)
  add_executable(${name} ${name}.cc)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE diamesh_client diamesh_core ${ARGN})
  add_dependencies(${name} diameshd)
  add_test(NAME bench_smoke_${name} COMMAND ${name} --quick)
  set_tests_properties(bench_smoke_${name} PROPERTIES TIMEOUT 120 LABELS bench)
endfunction()

# --- service_bench: diameshd on loopback (bytes on disk, Extract, Refine) ----
diamesh_server_bench(service_bench absl::flat_hash_set)

# --- pipeline_bench: the stages of Section 6 on synthetic volumes ------------
add_executable(pipeline_bench pipeline_bench.cc)
target_link_libraries(pipeline_bench PRIVATE diamesh_experiment diamesh_core)
add_test(NAME bench_smoke_pipeline_bench COMMAND pipeline_bench --quick)
set_tests_properties(bench_smoke_pipeline_bench PROPERTIES TIMEOUT 120 LABELS bench)

# --- extract_bench: ExtractToMesh's client cost per simplex, 1e5 to 1e7 -------
diamesh_server_bench(extract_bench)

# --- refine_latency_bench: single refines on 10^6 to 10^8 tetrahedra --------
diamesh_server_bench(refine_latency_bench absl::flat_hash_set)

# --- cube_store_bench: cube page formats and compression, bytes after compaction
add_executable(cube_store_bench cube_store_bench.cc)
target_include_directories(cube_store_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(cube_store_bench PRIVATE diamesh_store diamesh_core)

# --- memory_bench: steady RSS with many big meshes under --cache-bytes ------
diamesh_server_bench(memory_bench)

# --- file_output_bench: whole triangulate processes per output format ------
add_executable(file_output_bench file_output_bench.cc)
target_include_directories(file_output_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(file_output_bench PRIVATE diamesh_core)
target_compile_definitions(file_output_bench PRIVATE DIAMESH_CLI="$<TARGET_FILE:diamesh>")
add_dependencies(file_output_bench diamesh)
add_test(NAME bench_smoke_file_output_bench COMMAND file_output_bench --quick)
set_tests_properties(bench_smoke_file_output_bench PROPERTIES TIMEOUT 120 LABELS bench)

# --- --help: every benchmark prints its header comment ----------------------
# The leading // comment of NAME.cc (what it measures and its flags) becomes
# bench_usage/NAME_usage.h, read by bench::ExitOnHelp.
foreach(b balance_bench triangulate_bench encoding_bench pipeline_bench service_bench
          extract_bench refine_latency_bench cube_store_bench memory_bench file_output_bench)
  if(NOT TARGET ${b})
    continue()
  endif()
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/${b}.cc)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${src})
  file(STRINGS ${src} lines)
  set(usage "")
  foreach(line IN LISTS lines)
    if(NOT line MATCHES "^//")
      break()
    endif()
    string(REGEX REPLACE "^// ?" "" line "${line}")
    string(APPEND usage "${line}\n")
  endforeach()
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/bench_usage/${b}_usage.h.tmp
       "// Generated from ${b}.cc's header comment (bench/CMakeLists.txt).\n"
       "inline constexpr char kUsage[] = R\"usage(${usage})usage\";\n")
  configure_file(${CMAKE_CURRENT_BINARY_DIR}/bench_usage/${b}_usage.h.tmp
                 ${CMAKE_CURRENT_BINARY_DIR}/bench_usage/${b}_usage.h COPYONLY)
  target_include_directories(${b} PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/bench_usage)
  target_compile_definitions(${b} PRIVATE DIAMESH_BENCH_USAGE="${b}_usage.h")
  # Seconds at most: --help must not start the benchmark.
  add_test(NAME bench_help.${b} COMMAND ${b} --help)
  set_tests_properties(bench_help.${b} PROPERTIES TIMEOUT 10 PASS_REGULAR_EXPRESSION "${b}")
endforeach()
